//! Monte Carlo studies in parallel (rayon), reproducible whatever the thread count.

use rayon::prelude::*;

/// The seed of run `index` of a study seeded with `seed` (SplitMix64 of both), so that each run's
/// randomness depends only on the study's seed and the run's index.
#[must_use]
pub fn run_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed
        ^ index
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Runs `run(index, seed_of_index)` for `index in 0..runs` in parallel on the current rayon pool
/// and returns the results in index order. `progress` is called once per finished run.
#[must_use]
pub fn monte_carlo<T, F, G>(runs: usize, seed: u64, run: F, progress: G) -> Vec<T>
where
    T: Send,
    F: Fn(usize, u64) -> T + Sync,
    G: Fn() + Sync,
{
    // one run per task, so that an idle thread can always take the next run (rayon otherwise
    // runs long stretches of runs as one sequential piece, and the study's end waits on it)
    (0..runs)
        .into_par_iter()
        .with_max_len(1)
        .map(|i| {
            let r = run(i, run_seed(seed, i as u64));
            progress();
            r
        })
        .collect()
}
