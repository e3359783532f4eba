//! Writing an EXR: the beauty's RGBA and any layers as float32 channels of one ZIP-compressed part,
//! through the atomic write, with the image's metadata in the header.

use std::path::Path;

use exr::prelude::WritableImage;
use exr::prelude::{AttributeValue, Encoding, Image, Layer, LayerAttributes, SmallVec};

use super::{exr_error, text, ExrLayer, ImageMeta};
use crate::output::atomic::write_atomically;
use crate::output::{check_size, OutputError, VERSION};

/// An integer attribute, or its decimal text where it does not fit OpenEXR's only integer type.
fn int_attribute(v: u32) -> AttributeValue {
    match i32::try_from(v) {
        Ok(i) => AttributeValue::I32(i),
        Err(_) => AttributeValue::Text(text(&v.to_string())),
    }
}

/// Writes linear float32 RGBA with vkrt.* header attributes (spp, seed and maxDepth as integers
/// where they fit in an i32, scene and version as text). Rows are top to bottom.
pub fn write_exr(
    path: &Path,
    width: u32,
    height: u32,
    rgba: &[f32],
    meta: &ImageMeta,
) -> Result<(), OutputError> {
    write_exr_layers(path, width, height, rgba, &[], meta)
}

/// `write_exr` with `layers` beside the RGBA, in one part (single-part files open everywhere).
pub fn write_exr_layers(
    path: &Path,
    width: u32,
    height: u32,
    rgba: &[f32],
    layers: &[ExrLayer],
    meta: &ImageMeta,
) -> Result<(), OutputError> {
    use exr::prelude::{AnyChannel, AnyChannels, FlatSamples};
    check_size(path, width, height, rgba)?;
    let (w, area) = (width as usize, width as usize * height as usize);
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = ["R", "G", "B", "A"]
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let values = rgba.iter().skip(c).step_by(4).copied().collect();
            AnyChannel::new(*name, FlatSamples::F32(values))
        })
        .collect();
    let mut attributes = LayerAttributes {
        software_name: Some(text(&format!("vkrt {VERSION}"))),
        ..Default::default()
    };
    for layer in layers {
        for (name, (_, values)) in layer.channel_names().into_iter().zip(&layer.channels) {
            if values.len() != area {
                return Err(OutputError::BadSize {
                    path: path.to_owned(),
                    width,
                    height,
                    len: values.len(),
                });
            }
            if channels.iter().any(|c| c.name.to_string() == name) {
                return Err(OutputError::Encode {
                    path: path.to_owned(),
                    source: format!("channel {name} appears twice").into(),
                });
            }
            channels.push(AnyChannel::new(
                name.as_str(),
                FlatSamples::F32(values.clone()),
            ));
        }
        attributes.other.insert(
            text(&format!("vkrt.layer.{}", layer.key())),
            AttributeValue::Text(text(&layer.about)),
        );
    }
    for (key, value) in [
        ("vkrt.spp", int_attribute(meta.spp)),
        ("vkrt.seed", int_attribute(meta.seed)),
        ("vkrt.maxDepth", int_attribute(meta.max_depth)),
        ("vkrt.scene", AttributeValue::Text(text(&meta.scene))),
        ("vkrt.version", AttributeValue::Text(text(VERSION))),
    ] {
        attributes.other.insert(text(key), value);
    }
    for (key, value) in meta.attributes.iter().map(|(k, v)| (k.as_str(), v)).chain([
        ("vkrt.sampler", &meta.sampler),
        ("vkrt.denoiser", &meta.denoiser),
    ]) {
        if !value.is_empty() {
            attributes
                .other
                .insert(text(key), AttributeValue::Text(text(value)));
        }
    }
    // ZIP is lossless and, unlike PIZ, does well on noisy float data.
    let layer = Layer::new(
        (w, height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let image = Image::from_layer(layer);
    write_atomically(path, |out| {
        image
            .write()
            .to_buffered(out)
            .map_err(|e| exr_error(path, "writing", e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    use exr::prelude::{ReadChannels, ReadLayers};

    use crate::output::tests::{meta, TempDir};

    #[test]
    fn exr_integer_attributes_are_integers() {
        let dir = TempDir::new("exr-int");
        let path = dir.0.join("a.exr");
        let m = ImageMeta { seed: 42, ..meta() };
        write_exr(&path, 1, 1, &[1.0, 2.0, 3.0, 1.0], &m).unwrap();
        let image = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes();
        let image = image.from_file(&path).unwrap();
        let other: HashMap<_, _> = image
            .attributes
            .other
            .iter()
            .chain(&image.layer_data[0].attributes.other)
            .collect();
        for key in ["vkrt.spp", "vkrt.seed", "vkrt.maxDepth"] {
            assert!(
                matches!(other[&text(key)], AttributeValue::I32(_)),
                "{key}: {:?}",
                other[&text(key)]
            );
        }
        for key in ["vkrt.scene", "vkrt.version"] {
            assert!(
                matches!(other[&text(key)], AttributeValue::Text(_)),
                "{key}"
            );
        }
    }
}
