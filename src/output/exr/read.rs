//! Reading an EXR back: every channel of the first part by name, or just its RGBA, with the
//! `vkrt.*` attributes. The header is checked against the file first, so a corrupt or hostile
//! file cannot make the exr crate allocate what the file does not hold.

use std::collections::HashMap;
use std::path::Path;

use exr::prelude::{AttributeValue, ReadChannels, ReadLayers, Text};

use super::exr_error;
use crate::output::OutputError;

/// Every channel of an EXR's first part by full name (values as f32, rows top to bottom), with
/// its width, height and `vkrt.*` attributes.
pub struct ExrChannels {
    pub width: u32,
    pub height: u32,
    pub channels: std::collections::BTreeMap<String, Vec<f32>>,
    pub attributes: HashMap<String, String>,
}

pub fn read_exr_channels(path: &Path) -> Result<ExrChannels, OutputError> {
    check_exr(path)?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| exr_error(path, "reading", e))?;
    let layer = &image.layer_data;
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| {
            (
                String::from_utf8_lossy(c.name.bytes()).into_owned(),
                c.sample_data.values_as_f32().collect(),
            )
        })
        .collect();
    Ok(ExrChannels {
        width: layer.size.width() as u32,
        height: layer.size.height() as u32,
        channels,
        attributes: vkrt_attributes(image.attributes.other.iter().chain(&layer.attributes.other)),
    })
}

/// The header's claimed size against the file, before the exr crate allocates from it.
fn check_exr(path: &Path) -> Result<(), OutputError> {
    std::fs::metadata(path).map_err(|source| OutputError::Io {
        path: path.to_owned(),
        action: "reading",
        source,
    })?;
    crate::scene::exr_header::check_exr_file(path).map_err(|message| OutputError::Decode {
        path: path.to_owned(),
        source: message.into(),
    })
}

/// An EXR read back: width, height, RGBA pixels and the `vkrt.*` attributes.
pub type ExrImage = (u32, u32, Vec<f32>, HashMap<String, String>);

/// Reads an EXR's first RGBA layer as f32 (rows top to bottom) and its vkrt.* attributes as strings.
pub fn read_exr(path: &Path) -> Result<ExrImage, OutputError> {
    check_exr(path)?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| (size.width(), vec![0.0f32; 4 * size.area()]),
            |(w, px): &mut (usize, Vec<f32>), p, (r, g, b, a): (f32, f32, f32, f32)| {
                let i = 4 * (p.y() * *w + p.x());
                px[i..i + 4].copy_from_slice(&[r, g, b, a]);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| exr_error(path, "reading", e))?;
    let layer = &image.layer_data;
    let attributes = vkrt_attributes(image.attributes.other.iter().chain(&layer.attributes.other));
    let (w, h) = (layer.size.width() as u32, layer.size.height() as u32);
    Ok((w, h, layer.channel_data.pixels.1.clone(), attributes))
}

/// The `vkrt.*` attributes as strings. Custom attributes of a single-part file may be filed as
/// image- or layer-level, so callers pass both.
fn vkrt_attributes<'a>(
    all: impl Iterator<Item = (&'a Text, &'a AttributeValue)>,
) -> HashMap<String, String> {
    let mut attributes = HashMap::new();
    for (key, value) in all {
        let key = String::from_utf8_lossy(key.bytes()).into_owned();
        if !key.starts_with("vkrt.") {
            continue;
        }
        let value = match value {
            AttributeValue::I32(i) => i.to_string(),
            AttributeValue::Text(t) => String::from_utf8_lossy(t.bytes()).into_owned(),
            other => format!("{other:?}"),
        };
        attributes.insert(key, value);
    }
    attributes
}
