//! The verdict on images of known noise: Gaussian means and chi-square variance estimates drawn
//! as a render's would be (n samples per pixel), so the false-positive rate and the power can be
//! counted over many trials in milliseconds. The renders' own calibration is
//! tests/render_compare.rs.

use super::stats::Normals as Rng;
use super::verdict::{verdict, Options, POWER};
use super::{Estimate, Noise};

const W: u32 = 32;
const H: u32 = 32;
const SPP: f64 = 8.0;

/// The truth: a gradient with a dark corner, and each pixel's per-sample standard deviation
/// (larger where it is brighter, as a render's is).
fn truth(i: usize) -> ([f64; 3], [f64; 3]) {
    let (x, y) = (
        (i as u32 % W) as f64 / W as f64,
        (i as u32 / W) as f64 / H as f64,
    );
    let mean = [0.2 + x, 0.5 * (x + y) + 0.05, 0.1 + 0.8 * y * y];
    (mean, mean.map(|m| 0.8 * m + 0.05))
}

/// A render of the truth scaled by `gain`: means of SPP samples, with their estimated variance
/// (the sample variance over SPP, SPP - 1 degrees of freedom) when `with_variance`.
fn render(rng: &mut Rng, gain: f64, with_variance: bool) -> Estimate {
    let n = (W * H) as usize;
    let (mut mean, mut variance) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let (m, sd) = truth(i);
        let mut px = [0.0; 3];
        let mut var = [0.0; 3];
        for c in 0..3 {
            px[c] = gain * m[c] + sd[c] * rng.next() / SPP.sqrt();
            let chi2: f64 = (0..SPP as usize - 1).map(|_| rng.next().powi(2)).sum();
            var[c] = sd[c] * sd[c] * chi2 / (SPP - 1.0) / SPP;
        }
        mean.push(px);
        variance.push(var);
    }
    Estimate {
        variance: with_variance.then_some(variance),
        samples: Some(vec![SPP; n]),
        ..Estimate::from_mean("synthetic.exr", W, H, mean)
    }
}

fn exact() -> Estimate {
    let mean = (0..(W * H) as usize).map(|i| truth(i).0).collect();
    Estimate::from_mean("exact.exr", W, H, mean)
}

/// Of `trials` comparisons made by `pair`, the share the verdict calls different.
fn rejection_rate(
    trials: usize,
    o: &Options,
    mut pair: impl FnMut() -> (Estimate, Estimate),
) -> f64 {
    let rejected = (0..trials)
        .filter(|_| {
            let (t, r) = pair();
            !verdict(&t, &r, o).expect("verdict").same()
        })
        .count();
    rejected as f64 / trials as f64
}

/// Independent renders of the same image are called different at the family-wise alpha, with
/// each kind of reference: its own variance, none (exact), or samples stated or recorded.
/// 1000 trials at alpha 0.01 expect 10 rejections (a 5% rate would give 50); the bounds are
/// binomial tails below 0.3%.
#[test]
fn the_false_positive_rate_is_alpha() {
    let o = Options::default();
    let mut rng = Rng::new(0x5eed_0001);
    let noisy = rejection_rate(1000, &o, || {
        (render(&mut rng, 1.0, true), render(&mut rng, 1.0, true))
    });
    let exact_rate = rejection_rate(1000, &o, || (render(&mut rng, 1.0, true), exact()));
    let recorded = rejection_rate(1000, &o, || {
        (render(&mut rng, 1.0, true), render(&mut rng, 1.0, false))
    });
    let unstated = rejection_rate(200, &o, || {
        let r = Estimate {
            samples: None,
            ..render(&mut rng, 1.0, false)
        };
        (render(&mut rng, 1.0, true), r)
    });
    let stated = Options {
        reference_spp: Some(SPP),
        ..o
    };
    let stated_rate = rejection_rate(1000, &stated, || {
        let r = Estimate {
            samples: None,
            ..render(&mut rng, 1.0, false)
        };
        (render(&mut rng, 1.0, true), r)
    });
    println!(
        "false positives at alpha 0.01: noisy {noisy}, exact {exact_rate}, recorded spp \
         {recorded}, stated spp {stated_rate}, unstated {unstated}"
    );
    let rates = [
        ("noisy", noisy),
        ("exact", exact_rate),
        ("recorded spp", recorded),
        ("stated spp", stated_rate),
    ];
    for (what, rate) in rates {
        assert!((0.003..=0.021).contains(&rate), "{what}: rate {rate}");
    }
    // A reference that records no samples and states none counts as exact: its noise is then
    // missed, and the rate is far above alpha (what --reference-spp is for).
    assert!(
        unstated > 0.2,
        "an unstated noisy reference: rate {unstated}"
    );
}

/// A uniform bias of the reported detectable size is caught at about the stated 95%; a quarter
/// of it at little more than alpha.
#[test]
fn the_reported_detectable_bias_is_caught_at_the_stated_power() {
    let o = Options::default();
    let mut rng = Rng::new(0x5eed_0002);
    let (mut caught, mut caught_small, trials) = (0, 0, 400);
    let mut sizes = Vec::new();
    for _ in 0..trials {
        let (t, r) = (render(&mut rng, 1.0, true), render(&mut rng, 1.0, true));
        let b = verdict(&t, &r, &o)
            .expect("verdict")
            .detectable_bias()
            .expect("a bias");
        sizes.push(b);
        let biased = render(&mut rng, 1.0 + b, true);
        caught += !verdict(&biased, &r, &o).expect("verdict").same() as usize;
        let small = render(&mut rng, 1.0 + b / 4.0, true);
        caught_small += !verdict(&small, &r, &o).expect("verdict").same() as usize;
    }
    let (rate, small) = (
        caught as f64 / trials as f64,
        caught_small as f64 / trials as f64,
    );
    sizes.sort_by(f64::total_cmp);
    println!(
        "detectable bias {:.4} (median), caught {rate} (stated {POWER}); a quarter of it caught {small}",
        sizes[trials / 2]
    );
    // Binomial(400, 0.95): standard deviation 1.1%.
    assert!((0.915..=0.98).contains(&rate), "caught {rate}");
    assert!(
        small < 0.06,
        "a quarter of the detectable bias caught {small}"
    );
}

#[test]
fn noise_is_taken_from_where_the_files_have_it() {
    let mut rng = Rng::new(7);
    let o = Options::default();
    let (t, r) = (render(&mut rng, 1.0, true), render(&mut rng, 1.0, true));
    let v = verdict(&t, &r, &o).expect("verdict");
    assert_eq!(
        (v.test_noise.clone(), v.reference_noise.clone()),
        (Noise::Layer, Noise::Layer)
    );
    let v = verdict(&t, &exact(), &o).expect("verdict");
    assert_eq!(v.reference_noise, Noise::Exact);
    let stated = Options {
        reference_spp: Some(64.0),
        ..o
    };
    let v = verdict(&t, &exact(), &stated).expect("verdict");
    assert_eq!(v.reference_noise, Noise::Scaled { spp: "64".into() });
    // A test without variance takes the reference's, over its own samples.
    let bare = Estimate {
        variance: None,
        ..t.clone()
    };
    let v = verdict(&bare, &r, &o).expect("verdict");
    assert_eq!(v.test_noise, Noise::Scaled { spp: "8".into() });
    // Neither has any: an error naming the test.
    let e = verdict(&bare, &exact(), &o).expect_err("no noise anywhere");
    assert!(
        e.to_string()
            .starts_with("synthetic.exr: has no variance layer"),
        "{e}"
    );
    // --reference-spp beside a variance layer is a mistake.
    let e = verdict(&t, &r, &stated).expect_err("both");
    assert!(e.to_string().contains("--reference-spp"), "{e}");
    // Sizes must match.
    let small = Estimate::from_mean("small.exr", 2, 2, vec![[0.0; 3]; 4]);
    let e = verdict(&t, &small, &o).expect_err("sizes");
    assert_eq!(
        e.to_string(),
        "synthetic.exr: is 32x32, but small.exr is 2x2"
    );
}

/// Noiseless pixels: equal values pass, a difference beyond rounding fails, and rounding itself
/// (2^-20 of the value) passes.
#[test]
fn noiseless_images_differ_only_beyond_rounding() {
    let n = (W * H) as usize;
    let zero = |name: &str, v: f64| Estimate {
        variance: Some(vec![[0.0; 3]; n]),
        samples: Some(vec![SPP; n]),
        ..Estimate::from_mean(name, W, H, vec![[v; 3]; n])
    };
    let o = Options::default();
    assert!(verdict(&zero("a", 1.0), &zero("b", 1.0), &o)
        .unwrap()
        .same());
    assert!(
        verdict(&zero("a", 1.0 + 1.0 / 1048576.0), &zero("b", 1.0), &o)
            .unwrap()
            .same()
    );
    assert!(!verdict(&zero("a", 1.001), &zero("b", 1.0), &o)
        .unwrap()
        .same());
    assert!(verdict(&zero("a", 0.0), &zero("b", 0.0), &o)
        .unwrap()
        .same());
}
