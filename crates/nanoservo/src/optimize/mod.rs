//! Numerical search behind one interface ([`Optimizer`]), for identification and tuning.

pub(crate) mod differential_evolution;

use differential_evolution::DeSettings;

/// Outcome of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct Optimum {
    /// Best point.
    pub x: Vec<f64>,
    /// Its cost.
    pub cost: f64,
    /// Cost evaluations spent.
    pub evaluations: usize,
}

/// A box-constrained minimiser. `starts` are points to include (e.g. the paper's parameters);
/// `progress(done, total)` reports evaluations.
pub trait Optimizer {
    /// Name for reports.
    fn name(&self) -> &'static str;
    /// Minimise `cost` over `bounds` within a budget of about `budget` evaluations.
    fn minimise(
        &self,
        bounds: &[(f64, f64)],
        starts: &[Vec<f64>],
        budget: usize,
        cost: &(dyn Fn(&[f64]) -> f64 + Sync),
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Optimum {
        self.minimise_bounded(bounds, starts, budget, &|x, _| cost(x), progress)
    }

    /// [`Optimizer::minimise`] with a cost that may stop early: `cost(x, bound)` must return
    /// the exact cost whenever it is at most `bound`, and may return any value above `bound`
    /// otherwise (a search that only needs to know "worse than `bound`" passes the cost it
    /// compares with). The result is the same as with the exact cost.
    fn minimise_bounded(
        &self,
        bounds: &[(f64, f64)],
        starts: &[Vec<f64>],
        budget: usize,
        cost: &(dyn Fn(&[f64], f64) -> f64 + Sync),
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Optimum;
}

/// Differential evolution (Storn & Price), current-to-best/1/bin:
/// `v = x_i + F (x_best - x_i) + F (x_r1 - x_r2)`, binomial crossover, seeded and parallel
/// over each generation. Population `max(8, 5 x dimension)` (at most half the budget),
/// generations from the budget, so that the evaluations never exceed a budget of 16 or more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DifferentialEvolution {
    /// Random stream seed.
    pub seed: u64,
}

impl Optimizer for DifferentialEvolution {
    fn name(&self) -> &'static str {
        "differential evolution (current-to-best/1/bin)"
    }
    fn minimise_bounded(
        &self,
        bounds: &[(f64, f64)],
        starts: &[Vec<f64>],
        budget: usize,
        cost: &(dyn Fn(&[f64], f64) -> f64 + Sync),
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Optimum {
        let population = (5 * bounds.len()).max(8).min(budget / 2).max(4);
        let generations = (budget / population).saturating_sub(1).max(1);
        let total = population * (generations + 1);
        let r = differential_evolution::minimise_bounded(
            bounds,
            starts,
            cost,
            DeSettings {
                population,
                generations,
                seed: self.seed,
            },
            &|g| progress(population * (g + 1), total),
        );
        Optimum {
            x: r.best,
            cost: r.cost,
            evaluations: r.evaluations,
        }
    }
}
