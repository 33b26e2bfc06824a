//! Shared helpers of singid's criterion benches.

pub mod baseline;
pub mod configs;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::Robot;

/// `count` configurations of `robot`, each joint uniform within its limits (±π when it has
/// none), from a fixed `seed` so every run measures the same inputs.
///
/// ```
/// let qs = singid_bench::random_configurations(&singid::catalog::ur5(), 4, 7);
/// assert_eq!((qs.len(), qs[0].len()), (4, 6));
/// ```
#[must_use]
pub fn random_configurations(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            robot
                .joints()
                .iter()
                .map(|joint| match joint.limits {
                    Some(l) => rng.random_range(l.lower..=l.upper),
                    None => rng.random_range(-std::f64::consts::PI..=std::f64::consts::PI),
                })
                .collect()
        })
        .collect()
}

/// Cycles through a fixed set of inputs, so a bench does not measure one cached configuration.
#[derive(Debug, Clone)]
pub struct Cycle<T> {
    items: Vec<T>,
    next: usize,
}

impl<T> Cycle<T> {
    /// A cycle over `items`, starting at the first.
    ///
    /// # Panics
    /// When `items` is empty.
    #[must_use]
    pub fn new(items: Vec<T>) -> Self {
        assert!(!items.is_empty(), "a cycle needs at least one item");
        Self { items, next: 0 }
    }

    /// The next item, wrapping around at the end.
    pub fn next_item(&mut self) -> &T {
        let item = &self.items[self.next];
        self.next = (self.next + 1) % self.items.len();
        item
    }
}
