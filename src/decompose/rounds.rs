//! Steps 2–4 of [`decompose`](super::decompose()): the dependency DAG of every guard over the
//! whole mesh, the first growth, recentring after each growth, and global rounds.
//!
//! What: the DAGs of the input guards (or of the cover's seeds, module `seeds`) are grown into
//! parts; recentring steps (module `recentre`) move the guards and regrow while fewer tets are
//! left over; then a global round chooses one new guard per large leftover component
//! (`leftovers::choose_global`) and regrows everything from the enlarged guard set, up to
//! [`Options::global_rounds`](super::Options::global_rounds) times. New guards are not
//! inserted yet (the rule works for any point strictly inside a tet), so the mesh and the
//! DAGs stay valid throughout; the winners are inserted after (`Run::insert_winners`).
//!
//! Guarantee: with two or more threads, the next round is computed alongside each recentring
//! step from the colours before it, which is the round that follows if the step is rejected:
//! the result is the same for any thread count.
//!
//! Cost: one DAG per guard (module `dependency`), one growth (module `grow`) per round and
//! per recentring step.

use super::dependency::{self, Context, Region, Rule};
use super::grow;
use super::insert::MeshEditor;
use super::leftovers;
use super::run::{context, GuardMeta, Run};
use super::GuardOrigin;
use crate::error::Result;
use crate::mesh::{Csr, NONE};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The whole mesh as the region of steps 2–4, and the vertex → tets map when the rule needs
/// it. The mesh does not change during those steps.
pub(super) struct Whole {
    tets: Vec<u32>,
    vertex_tets: Option<Csr>,
}

impl Whole {
    fn new(ed: &MeshEditor, rule: Rule) -> Whole {
        Whole {
            tets: (0..ed.mesh.tets.len() as u32).collect(),
            vertex_tets: (rule != Rule::Face).then(|| ed.mesh.vertex_tets()),
        }
    }

    /// Every tet, at its own position.
    pub fn region(&self) -> Region<'_> {
        Region {
            tets: &self.tets,
            local: &self.tets,
            allowed: None,
        }
    }

    /// The dependency rule's inputs over `ed`'s mesh.
    pub fn context<'a>(&'a self, ed: &'a MeshEditor) -> Context<'a> {
        context(ed, self.vertex_tets.as_ref())
    }
}

/// A global round (see [`Run::next_round`]).
struct NextRound {
    choices: Vec<leftovers::Choice>,
    graphs: Vec<dependency::Graph>,
    colour: Vec<u32>,
    /// Seconds spent choosing the guards, building their DAGs, regrowing.
    seconds: [f64; 3],
}

impl Run<'_> {
    /// Steps 2–4 (see the module doc): on return every guard has its colours in `colour`,
    /// the winners not inserted yet.
    pub(super) fn grow_globally(&mut self) -> Result<()> {
        let bar = self
            .progress
            .stage("grow", self.opts.global_rounds as u64 + 1);
        let whole = Whole::new(&self.ed, self.opts.rule);
        self.first_growth(&whole)?;
        // With one thread a round computed alongside a recentring step would only add work.
        let ahead_ok = rayon::current_num_threads() > 1;
        loop {
            let round = self.stats.global_rounds;
            let left_before_recentre = self.left();
            let steps = if round == 0 {
                self.opts.recentre_rounds
            } else {
                self.opts.recentre_later_rounds
            };
            let (left, ahead) = self.recentre_steps(&whole, steps, ahead_ok);
            if round == 0 {
                let mut nonempty = vec![false; self.metas.len()];
                for &c in &self.colour {
                    if c != NONE {
                        nonempty[c as usize] = true;
                    }
                }
                self.stats.grown_parts = nonempty.iter().filter(|&&x| x).count();
                self.stats.recentred_leftover_tets = left;
                self.stats.first_leftover_tets = left_before_recentre;
            }
            bar.inc(1);
            if left == 0 || round >= self.opts.global_rounds {
                break;
            }
            // (A round computed alongside a recentring step is in `timings.recentre`.)
            let next = match ahead {
                Some(next) => next,
                None => {
                    let next = self.next_round(&whole, &AtomicBool::new(false));
                    if let Some(r) = &next {
                        self.timings.leftovers += r.seconds[0];
                        self.timings.dependency += r.seconds[1];
                        self.timings.grow += r.seconds[2];
                    }
                    next
                }
            };
            let Some(next) = next else {
                break;
            };
            self.add_global_round(next);
        }
        bar.finish();
        self.graphs = Vec::new();
        self.stats.global_leftover_tets = self.left();
        Ok(())
    }

    /// The DAG of every input guard, the seeds by cover when asked (module `seeds`), and the
    /// first growth.
    fn first_growth(&mut self, whole: &Whole) -> Result<()> {
        let opts = self.opts;
        let (ctx, region) = (whole.context(&self.ed), whole.region());
        let t = Instant::now();
        self.graphs = self
            .metas
            .par_iter()
            .map(|m| {
                let roots = self.ed.tets_containing(&m.position);
                dependency::build(&ctx, &region, &m.position, &roots, opts.rule, opts.strict)
            })
            .collect();
        self.timings.dependency += t.elapsed().as_secs_f64();
        if opts.seed_candidates > 0 {
            let t = Instant::now();
            self.seed_by_cover(whole)?;
            self.timings.seeds = t.elapsed().as_secs_f64();
        }
        let t = Instant::now();
        self.colour = if self.graphs.is_empty() {
            vec![NONE; self.ed.mesh.tets.len()]
        } else {
            grow::grow(&region, &self.graphs, opts.priority)
        };
        self.timings.grow += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Up to `steps` recentring steps (`Run::recentre`), each kept only when fewer tets are
    /// left over (needs [`Options::chebyshev`](super::Options::chebyshev)). With `ahead_ok`
    /// and a global round still to come, the next round is computed alongside each step; a
    /// kept step stops it. Returns the tets left over and, when a step was rejected, the
    /// round computed alongside it (`None` when none was).
    fn recentre_steps(
        &mut self,
        whole: &Whole,
        steps: usize,
        ahead_ok: bool,
    ) -> (usize, Option<Option<NextRound>>) {
        let mut left = self.left();
        if left == 0 || !self.opts.chebyshev {
            return (left, None);
        }
        let t = Instant::now();
        let mut ahead = None;
        for _ in 0..steps {
            // The step, and whether it is kept (fewer tets left over); a kept step stops the
            // round computed alongside, which is then not needed.
            let stop = AtomicBool::new(false);
            let attempt = || {
                let r = self.recentre(whole, left)?;
                let left2 = r.2.iter().filter(|&&c| c == NONE).count();
                let kept = left2 < left;
                stop.store(kept, Ordering::Relaxed);
                Some((r, left2, kept))
            };
            let (attempt, next) = if ahead_ok && self.stats.global_rounds < self.opts.global_rounds
            {
                let (a, b) = rayon::join(attempt, || self.next_round(whole, &stop));
                (a, Some(b))
            } else {
                (attempt(), None)
            };
            let Some(((moved, rebuilt, c2), left2, true)) = attempt else {
                // Rejected: the round computed alongside ran to its end.
                ahead = next;
                break;
            };
            self.stats.recentred_guards += moved.len();
            self.stats.recentre_rounds += 1;
            for ((k, x), g) in moved.into_iter().zip(rebuilt) {
                self.metas[k].position = x;
                self.metas[k].vertex = NONE;
                self.graphs[k] = g;
            }
            self.colour = c2;
            left = left2;
        }
        self.timings.recentre += t.elapsed().as_secs_f64();
        (left, ahead)
    }

    /// The next global round from `colour`: one new guard per large leftover component
    /// (`leftovers::choose_global`; without any guard yet every component counts as large),
    /// the new guards' DAGs, and the regrowth of everything with `graphs` and the new DAGs.
    /// `None` when no guard is chosen, or when `stop` is set (it is checked between the
    /// stages and during the growth).
    fn next_round(&self, whole: &Whole, stop: &AtomicBool) -> Option<NextRound> {
        let opts = self.opts;
        let (ctx, region) = (whole.context(&self.ed), whole.region());
        let t = Instant::now();
        let min_tets = if !self.metas.is_empty() {
            opts.global_min_tets.max(1)
        } else {
            1
        };
        let choices = self.with_leftovers(min_tets, |picker, comps, local| {
            leftovers::choose_global(picker, comps, local, &self.colour, min_tets)
        });
        if choices.is_empty() || stop.load(Ordering::Relaxed) {
            return None;
        }
        let t_choose = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let fresh: Vec<dependency::Graph> = choices
            .par_iter()
            .map(|ch| {
                let roots = self.ed.tets_containing(&ch.point);
                dependency::build(&ctx, &region, &ch.point, &roots, opts.rule, opts.strict)
            })
            .collect();
        let t_dep = t.elapsed().as_secs_f64();
        let t = Instant::now();
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        let all: Vec<&dependency::Graph> = self.graphs.iter().chain(&fresh).collect();
        let colour = grow::grow_unless(&region, &all, opts.priority, usize::MAX, stop)?;
        Some(NextRound {
            choices,
            graphs: fresh,
            colour,
            seconds: [t_choose, t_dep, t.elapsed().as_secs_f64()],
        })
    }

    /// Take `next`: its guards (global, not inserted yet), their DAGs and its colours.
    fn add_global_round(&mut self, next: NextRound) {
        self.stats.global_rounds += 1;
        self.stats.global_guards += next.choices.len();
        let round = self.stats.global_rounds as u32;
        for ch in next.choices {
            let vertex = ch.vertex.unwrap_or(NONE);
            let origin = GuardOrigin::Global { round };
            self.metas.push(GuardMeta::new(vertex, ch.point, origin));
        }
        self.graphs.extend(next.graphs);
        self.colour = next.colour;
    }
}
