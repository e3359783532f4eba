//! `scene-gen`: glTF 2.0 scenes for vkrt's scale tests (issue 19).
//!
//! - `heightfield --triangles N -o FILE.glb`: one mesh of about N unique triangles;
//! - `instances --count N [--meshes K] [--seed S] -o FILE.glb`: N nodes over K small meshes;
//! - `textures --count N --size S [-o DIR]`: N quads, each with its own S x S PNG;
//! - `lights --count N [--seed S] -o FILE.glb`: N small emissive quads among walls over a floor.
//!
//! Every scene has a perspective camera that frames it from above at an angle and a directional
//! light (KHR_lights_punctual), so vkrt renders it as generated, with no default environment.
//! Each run ends with one line on stdout that scripts/scale/measure.sh reads:
//! `scene-gen: wrote PATH: T triangles (U unique), B bytes[, X texels] in S s`.

mod gltf;
mod heightfield;
mod instances;
mod lights;
mod textures;
mod vec3;

#[cfg(test)]
mod check;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "scene-gen", about = "glTF 2.0 scenes for vkrt's scale tests")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One grid mesh, a smooth height field, of about N triangles (GLB).
    Heightfield {
        /// Unique triangles: a number, or with a k, M or G suffix (powers of 1000): 1M, 4M, 16M.
        #[arg(long, value_parser = parse_count)]
        triangles: u64,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// N nodes each placing one of K small meshes at a random position, rotation and scale (GLB).
    Instances {
        /// Nodes (instances); k, M or G suffixes as for --triangles.
        #[arg(long, value_parser = parse_count, default_value = "100000")]
        count: u64,
        /// Distinct meshes: box, tetrahedron, octahedron, sphere, then prisms.
        #[arg(long, default_value_t = 4)]
        meshes: u32,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// N small emissive quads (2N emissive triangles) of four powers, low over a floor among
    /// walls, and no other light (GLB): the many-light scene.
    Lights {
        /// Light quads; k, M or G suffixes as for --triangles.
        #[arg(long, value_parser = parse_count, default_value = "10000")]
        count: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// N quads, each with its own S x S base-colour PNG beside DIR/scene.gltf.
    Textures {
        #[arg(long, value_parser = parse_count)]
        count: u64,
        /// Texture side, texels.
        #[arg(long, value_parser = parse_count)]
        size: u64,
        /// Per-texel noise amplitude in 8-bit levels (0: none; smaller, faster PNGs).
        #[arg(long, default_value_t = 6)]
        noise: u8,
        /// Directory for scene.gltf, scene.bin and the PNGs.
        #[arg(short, long, default_value = "scene-gen-textures")]
        output: PathBuf,
    },
}

/// A count with an optional k/K, M or G suffix (powers of 1000), decimals allowed before it:
/// `16M` = 16 000 000, `1.5k` = 1500.
pub fn parse_count(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mult) = match t.char_indices().last() {
        Some((i, 'k' | 'K')) => (&t[..i], 1e3),
        Some((i, 'm' | 'M')) => (&t[..i], 1e6),
        Some((i, 'g' | 'G')) => (&t[..i], 1e9),
        _ => (t, 1.0),
    };
    let x: f64 = num
        .parse()
        .map_err(|_| format!("{s:?}: give a number, optionally with k, M or G"))?;
    let n = (x * mult).round();
    if !(n.is_finite() && n >= 0.0 && n <= u64::MAX as f64) || (x * mult - n).abs() > 1e-6 * n {
        return Err(format!("{s:?}: not a whole, non-negative count"));
    }
    Ok(n as u64)
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let start = Instant::now();
    let line = match cli.command {
        Command::Heightfield { triangles, output } => {
            let w = heightfield::write(&output, triangles)?;
            format!(
                "scene-gen: wrote {}: {} triangles ({} unique), {} bytes, {} vertices",
                output.display(),
                w.triangles,
                w.triangles,
                w.bytes,
                w.vertices
            )
        }
        Command::Instances {
            count,
            meshes,
            seed,
            output,
        } => {
            let w = instances::write(&output, count, meshes, seed)?;
            format!(
                "scene-gen: wrote {}: {} triangles ({} unique), {} bytes, {count} instances",
                output.display(),
                w.triangles,
                w.unique,
                w.bytes
            )
        }
        Command::Lights {
            count,
            seed,
            output,
        } => {
            let w = lights::write(&output, count, seed)?;
            format!(
                "scene-gen: wrote {}: {} triangles ({} unique), {} bytes, {} emissive triangles",
                output.display(),
                w.triangles,
                w.triangles,
                w.bytes,
                w.emissive
            )
        }
        Command::Textures {
            count,
            size,
            noise,
            output,
        } => {
            let size = u32::try_from(size)
                .ok()
                .filter(|&s| s <= 16384)
                .ok_or_else(|| anyhow::anyhow!("--size {size}: at most 16384"))?;
            let w = textures::write(&output, count as usize, size, noise)?;
            format!(
                "scene-gen: wrote {}: {} triangles ({} unique), {} bytes, {} texels",
                output.join("scene.gltf").display(),
                w.triangles,
                w.triangles,
                w.bytes,
                w.texels
            )
        }
    };
    println!("{line} in {:.2} s", start.elapsed().as_secs_f64());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_count;

    #[test]
    fn counts_take_suffixes() {
        assert_eq!(parse_count("1M"), Ok(1_000_000));
        assert_eq!(parse_count("16M"), Ok(16_000_000));
        assert_eq!(parse_count("100k"), Ok(100_000));
        assert_eq!(parse_count("1.5K"), Ok(1500));
        assert_eq!(parse_count("4096"), Ok(4096));
        assert_eq!(parse_count("2G"), Ok(2_000_000_000));
        assert!(parse_count("1.5").is_err());
        assert!(parse_count("-3").is_err());
        assert!(parse_count("M").is_err());
        assert!(parse_count("12x").is_err());
    }
}
