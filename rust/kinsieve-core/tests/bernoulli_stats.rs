//! Frequencies of the 64-lane Bernoulli masks.
//!
//! Each lane's success count over n draws is Binomial(n, p); the 64 lanes' counts are tested
//! together by a chi-square with 64 degrees of freedom (sum of squared z-scores), and the total
//! by its z-score. Critical values: chi-square(64) exceeds 120.0 with probability below 1e-6;
//! |z| > 5 has probability below 6e-7. Seeds are fixed.

use kinsieve_core::bernoulli::Threshold;
use kinsieve_core::rng::{stream, Purpose};

const DRAWS: u64 = 200_000;
const CHI2_64_CRITICAL: f64 = 120.0;

fn lane_counts(p: f64, lanes: u64, seed: u64) -> [u64; 64] {
    let t = Threshold::new(p);
    let mut rng = stream(seed, Purpose::Swaps, 0);
    let mut counts = [0u64; 64];
    for _ in 0..DRAWS {
        let m = t.mask(lanes, &mut rng);
        assert_eq!(m & !lanes, 0, "a lane that was not asked about succeeded");
        for (lane, count) in counts.iter_mut().enumerate() {
            *count += m >> lane & 1;
        }
    }
    counts
}

fn assert_binomial(p: f64, counts: &[u64], n: u64) {
    let var = n as f64 * p * (1.0 - p);
    let chi2: f64 = counts
        .iter()
        .map(|&c| (c as f64 - n as f64 * p).powi(2) / var)
        .sum();
    let total: u64 = counts.iter().sum();
    let z =
        (total as f64 - (n * counts.len() as u64) as f64 * p) / (var * counts.len() as f64).sqrt();
    assert!(
        chi2 < CHI2_64_CRITICAL,
        "p = {p}: chi2 = {chi2:.1} over 64 lanes"
    );
    assert!(z.abs() < 5.0, "p = {p}: total z = {z:.2}");
}

#[test]
fn frequencies_match_p_on_every_lane() {
    for (i, p) in [
        0.5,
        0.3,
        0.1,
        0.9,
        std::f64::consts::FRAC_1_SQRT_2,
        1e-3,
        0.999,
    ]
    .into_iter()
    .enumerate()
    {
        assert_binomial(p, &lane_counts(p, u64::MAX, 10 + i as u64), DRAWS);
    }
}

#[test]
fn sparse_lane_sets_have_the_same_frequency() {
    // Fewer lanes asked about means fewer digits drawn; the frequency must not change.
    let lanes = 0x8000_0000_0001_0411u64;
    let counts = lane_counts(0.3, lanes, 3);
    let asked: Vec<u64> = (0..64)
        .filter(|l| lanes >> l & 1 == 1)
        .map(|l| counts[l])
        .collect();
    let var = DRAWS as f64 * 0.3 * 0.7;
    for c in asked {
        let z = (c as f64 - DRAWS as f64 * 0.3) / var.sqrt();
        assert!(z.abs() < 5.0, "z = {z}");
    }
}

#[test]
fn edge_probabilities_are_exact() {
    assert!(lane_counts(0.0, u64::MAX, 1).iter().all(|&c| c == 0));
    assert!(lane_counts(1.0, u64::MAX, 1).iter().all(|&c| c == DRAWS));
    // p = 1e-12 over 1.28e7 lane draws: expected 1.3e-5 successes; P(any) < 2e-5.
    assert_eq!(lane_counts(1e-12, u64::MAX, 2).iter().sum::<u64>(), 0);
    // p = 1 - 2^-40: expected 1.2e-5 failures.
    let near_one = 1.0 - 2f64.powi(-40);
    assert_eq!(
        lane_counts(near_one, u64::MAX, 3).iter().sum::<u64>(),
        DRAWS * 64
    );
}

#[test]
fn lanes_are_pairwise_independent() {
    // Joint outcomes of neighbouring lanes 0 and 1 against the product law (3 dof;
    // chi-square(3) exceeds 30.7 with probability below 1e-6).
    let p = 0.3;
    let t = Threshold::new(p);
    let mut rng = stream(4, Purpose::Swaps, 0);
    let mut joint = [0u64; 4];
    for _ in 0..DRAWS {
        let m = t.mask(u64::MAX, &mut rng);
        joint[(m & 3) as usize] += 1;
    }
    let expect = [(1.0 - p) * (1.0 - p), p * (1.0 - p), (1.0 - p) * p, p * p];
    let chi2: f64 = joint
        .iter()
        .zip(expect)
        .map(|(&o, e)| (o as f64 - e * DRAWS as f64).powi(2) / (e * DRAWS as f64))
        .sum();
    assert!(chi2 < 30.7, "chi2 = {chi2}");
}
