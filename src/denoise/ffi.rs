//! Open Image Denoise's C API, called through the `oidn` crate's bindings rather than its
//! `RayTracing` wrapper, for two reasons found in oidn 2.5.1: its `clean_aux(true)` sets a filter
//! parameter named "clean_aux", which OIDN does not know and silently ignores (the name is
//! "cleanAux"), and it always binds its input as "color", so it cannot run the albedo-only and
//! normal-only filters OIDN documents for prefiltering (OIDN picks the trained weights from
//! which images are bound: an albedo given as "color" gets the beauty's LDR weights).

use oidn::sys::*;
use std::ffi::{c_void, CStr};

/// An OIDN device, released on drop.
pub(super) struct Device(OIDNDevice);

impl Device {
    /// The CPU device: the same result on every machine vkrt runs on.
    pub(super) fn cpu() -> Result<Device, String> {
        // SAFETY: plain constructor calls; a null device reports its error through the null
        // handle, which oidnGetDeviceError accepts (it then returns the thread's last error).
        let raw = unsafe { oidnNewDevice(OIDNDeviceType_OIDN_DEVICE_TYPE_CPU) };
        if raw.is_null() {
            error_of(raw, "creating the CPU device")?;
            return Err("creating the CPU device failed".into());
        }
        let device = Device(raw);
        unsafe { oidnCommitDevice(raw) };
        error_of(raw, "committing the CPU device")?;
        Ok(device)
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: the handle came from oidnNewDevice and every filter made on it is released
        // before (Filter borrows the Device).
        unsafe { oidnReleaseDevice(self.0) }
    }
}

/// Err with OIDN's message if the device (or, for null, the thread) holds an error; clears it.
fn error_of(device: OIDNDevice, what: &str) -> Result<(), String> {
    let mut message: *const std::os::raw::c_char = std::ptr::null();
    // SAFETY: `message` is a valid out-pointer; the string it gets stays valid until the next
    // call on this device, and is copied at once.
    let code = unsafe { oidnGetDeviceError(device, &mut message) };
    if code == OIDNError_OIDN_ERROR_NONE {
        return Ok(());
    }
    let text = match message.is_null() {
        true => String::new(),
        false => unsafe { CStr::from_ptr(message) }
            .to_string_lossy()
            .into_owned(),
    };
    Err(format!("{what}: {text} (OIDN error {code})"))
}

/// Which images an `RT` filter is given, each FLOAT3 rows of `width` x `height` pixels.
pub(super) struct Images<'a> {
    pub color: Option<&'a [f32]>,
    pub albedo: Option<&'a [f32]>,
    pub normal: Option<&'a [f32]>,
}

/// Runs one `RT` filter at quality `high` and returns its output. `hdr` and `clean_aux` are
/// set only when a color image is bound: they describe the beauty, and OIDN's auxiliary-only
/// filters take neither.
pub(super) fn rt(
    device: &Device,
    width: u32,
    height: u32,
    images: &Images<'_>,
    hdr: bool,
    clean_aux: bool,
) -> Result<Vec<f32>, String> {
    let len = 3 * width as usize * height as usize;
    // OIDN reads `len` floats from each pointer: a shorter slice would be read past its end.
    for (name, image) in [
        ("color", images.color),
        ("albedo", images.albedo),
        ("normal", images.normal),
    ] {
        if let Some(image) = image.filter(|i| i.len() != len) {
            return Err(format!(
                "{name} has {} floats, not {len} ({width}x{height} RGB)",
                image.len()
            ));
        }
    }
    let mut output = vec![0.0f32; len];
    // SAFETY: the filter is released before `device` (Filter's Drop, within this call); every
    // bound image is a live slice of exactly `len` floats (checked above) that outlives the
    // filter's execution, OIDN only reads the inputs (the cast to *mut is its API's), and the
    // output is a separate allocation of `len` floats.
    unsafe {
        let filter = Filter(oidnNewFilter(device.0, c"RT".as_ptr()));
        if filter.0.is_null() {
            error_of(device.0, "creating an RT filter")?;
            return Err("creating an RT filter failed".into());
        }
        let bind = |name: &CStr, data: *mut c_void| {
            oidnSetSharedFilterImage(
                filter.0,
                name.as_ptr(),
                data,
                OIDNFormat_OIDN_FORMAT_FLOAT3,
                width as usize,
                height as usize,
                0,
                0,
                0,
            )
        };
        for (name, image) in [
            (c"color", images.color),
            (c"albedo", images.albedo),
            (c"normal", images.normal),
        ] {
            if let Some(image) = image {
                bind(name, image.as_ptr() as *mut c_void);
            }
        }
        bind(c"output", output.as_mut_ptr() as *mut c_void);
        if images.color.is_some() {
            oidnSetFilterBool(filter.0, c"hdr".as_ptr(), hdr);
            oidnSetFilterBool(filter.0, c"srgb".as_ptr(), false);
            oidnSetFilterBool(filter.0, c"cleanAux".as_ptr(), clean_aux);
        }
        oidnSetFilterInt(filter.0, c"quality".as_ptr(), OIDNQuality_OIDN_QUALITY_HIGH);
        oidnCommitFilter(filter.0);
        error_of(device.0, "committing the RT filter")?;
        // OIDN warns about an unknown parameter only when verbose, and ignores it: read it back,
        // so a misspelt name is an error rather than a silently different denoiser.
        if images.color.is_some() && oidnGetFilterBool(filter.0, c"cleanAux".as_ptr()) != clean_aux
        {
            return Err(format!("the RT filter did not take cleanAux = {clean_aux}"));
        }
        oidnExecuteFilter(filter.0);
        error_of(device.0, "running the RT filter")?;
    }
    Ok(output)
}

struct Filter(OIDNFilter);

impl Drop for Filter {
    fn drop(&mut self) {
        if !self.0.is_null() {
            // SAFETY: a handle from oidnNewFilter, released once.
            unsafe { oidnReleaseFilter(self.0) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64x64 beauty of albedo times light, with noise in the beauty and the albedo.
    fn noisy() -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let mut state = 12345u32;
        let mut rand = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        };
        let (mut color, mut albedo, mut normal) = (vec![], vec![], vec![]);
        for i in 0..64 * 64 {
            let a = if (i % 64) < 32 { 0.8 } else { 0.2 };
            for _ in 0..3 {
                albedo.push(a * (0.7 + 0.6 * rand()));
                color.push(a * 4.0 * rand() * rand());
            }
            normal.extend([0.0, 0.0, 1.0]);
        }
        (color, albedo, normal)
    }

    /// Why this module exists: the oidn crate's `clean_aux(true)` gives the same bits as
    /// `clean_aux(false)`, while cleanAux as OIDN spells it changes the result. If a later crate
    /// fixes it, the first assertion fails, and its wrapper may be used again.
    #[test]
    fn the_oidn_crates_clean_aux_does_not_reach_oidn_and_this_modules_does() {
        let (color, albedo, normal) = noisy();
        let crate_device = oidn::Device::cpu().expect("CPU device");
        let by_crate = |clean: bool| {
            let mut out = vec![0.0; color.len()];
            oidn::RayTracing::try_new(&crate_device)
                .expect("filter")
                .hdr(true)
                .clean_aux(clean)
                .image_dimensions(64, 64)
                .albedo_normal(&albedo, &normal)
                .filter(&color, &mut out)
                .expect("filter");
            out
        };
        assert!(
            by_crate(true) == by_crate(false),
            "the crate's clean_aux now works"
        );
        let device = Device::cpu().expect("CPU device");
        let images = Images {
            color: Some(&color),
            albedo: Some(&albedo),
            normal: Some(&normal),
        };
        let ours = |clean: bool| rt(&device, 64, 64, &images, true, clean).expect("filter");
        assert!(
            ours(false) == by_crate(false),
            "not the crate's filter without cleanAux"
        );
        assert!(ours(true) != ours(false), "cleanAux changed nothing");
        let short = Images {
            color: Some(&color[3..]),
            ..images
        };
        let e = rt(&device, 64, 64, &short, true, true).expect_err("a short color image");
        assert!(e.contains("color has 12285 floats"), "{e}");
    }
}
