//! `Proposal::propose_set`: a proposal that draws and weighs the whole set
//! in one call (what a vectorised model behind Python uses).

use metapf::filter::FilterBuilder;
use metapf::model::library::Ungm;
use metapf::model::{Proposal, StateModel, WholeSet};
use metapf::rng::{Rng, extend_key, from_key, purpose, stream};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The bootstrap proposal written as one whole-set call, with the same
/// per-particle streams the filter's own loop uses.
#[derive(Default)]
struct WholeBootstrap {
    calls: AtomicUsize,
    /// Fail at this step (once).
    fail_at: Option<usize>,
}

impl Proposal<Ungm> for WholeBootstrap {
    fn propose(&self, m: &Ungm, t: usize, prev: &f64, _y: &f64, rng: &mut Rng) -> (f64, f64) {
        (m.transition(t, prev, rng), 0.0)
    }

    fn propose_set(
        &self,
        m: &Ungm,
        set: WholeSet<'_, Ungm>,
        states: &mut Vec<f64>,
        lw: &mut Vec<f64>,
    ) -> Option<metapf::Result<()>> {
        if self.fail_at == Some(set.t) && self.calls.fetch_add(1, Ordering::Relaxed) == 0 {
            states.clear();
            return Some(Err(metapf::Error::input("model", "refused on purpose")));
        }
        states.clear();
        lw.clear();
        for i in 0..set.n {
            let mut rng = from_key(extend_key(set.key, &[i as u64]));
            let (x, base) = match set.prev {
                None => (m.initial(&mut rng), -(set.n as f64).ln()),
                Some((xs, lws)) => (m.transition(set.t, &xs[i], &mut rng), lws[i]),
            };
            lw.push(base + m.log_likelihood(set.t, &x, set.y));
            states.push(x);
        }
        Some(Ok(()))
    }
}

fn data() -> Vec<f64> {
    Ungm::default()
        .simulate(30, &mut stream(5, &[purpose::DATA]))
        .1
}

#[test]
fn a_whole_set_proposal_gives_the_per_particle_filter_to_the_bit() {
    let ys = data();
    let mut plain = FilterBuilder::new(Ungm::default())
        .particles(300)
        .seed(9)
        .build()
        .unwrap();
    let (_, a) = plain.run(&ys, |x| *x).unwrap();
    let mut whole = FilterBuilder::new(Ungm::default())
        .particles(300)
        .seed(9)
        .proposal(WholeBootstrap::default())
        .build()
        .unwrap();
    let (_, b) = whole.run(&ys, |x| *x).unwrap();
    assert_eq!(a, b);
    assert_eq!(
        plain.log_likelihood().to_bits(),
        whole.log_likelihood().to_bits()
    );
}

#[test]
fn a_failing_whole_set_step_leaves_the_filter_as_it_was() {
    let ys = data();
    let build = |fail_at| {
        FilterBuilder::new(Ungm::default())
            .particles(200)
            .seed(3)
            .proposal(WholeBootstrap {
                fail_at,
                ..Default::default()
            })
            .build()
            .unwrap()
    };
    let mut reference = build(None);
    let mut f = build(Some(10));
    for y in &ys[..10] {
        reference.step(y).unwrap();
        f.step(y).unwrap();
    }
    let before = f.particles().unwrap().states().to_vec();
    let e = f.step(&ys[10]).unwrap_err().to_string();
    assert!(e.contains("refused on purpose"), "{e}");
    assert_eq!(f.steps(), 10);
    assert_eq!(f.particles().unwrap().states(), &before[..]);
    assert_eq!(
        f.log_likelihood().to_bits(),
        reference.log_likelihood().to_bits()
    );
    // the step can be taken again, and the run goes on as if nothing failed
    for y in &ys[10..] {
        reference.step(y).unwrap();
        f.step(y).unwrap();
    }
    assert_eq!(
        f.log_likelihood().to_bits(),
        reference.log_likelihood().to_bits()
    );
    assert_eq!(
        f.particles().unwrap().states(),
        reference.particles().unwrap().states()
    );
}
