//! Independent evaluation of method.md §3–4 on the simulated trials, used
//! to check the simulator against the paper's figures without depending on
//! the derivation plugin (a second implementation of the same formulas).
#![allow(dead_code)]

use taskframe_core::phase::{PhaseParams, PhaseSet, Segment};
use taskframe_core::signal::EmgParams;
use taskframe_core::Trial;

/// Metrics of one axis (method.md §3, eqs. 2–5, 8–10).
#[derive(Debug, Clone, Copy)]
pub struct AxisMetrics {
    pub f1: f64,
    pub f2: f64,
    pub w_pos: f64,
    pub w_force: f64,
    pub q_k: f64,
    pub q_b: f64,
    pub q_m: f64,
    pub offset: f64,
}

/// `a / b` with `a/0 = ∞` (a > 0) and `0/0 = 0`.
pub fn div(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        if a > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    } else {
        a / b
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn range(v: &[f64]) -> f64 {
    let mx = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let mn = v.iter().cloned().fold(f64::INFINITY, f64::min);
    mx - mn
}

fn deriv(v: &[f64], h: f64) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|j| {
            if j == 0 {
                (v[1] - v[0]) / h
            } else if j == n - 1 {
                (v[n - 1] - v[n - 2]) / h
            } else {
                (v[j + 1] - v[j - 1]) / (2.0 * h)
            }
        })
        .collect()
}

fn norm(v: &[f64]) -> Vec<f64> {
    let m = mean(v);
    let r = range(v) / 2.0;
    v.iter()
        .map(|x| if r == 0.0 { 0.0 } else { (x - m) / r })
        .collect()
}

fn q(a: &[f64], b: &[f64]) -> f64 {
    let (a, b) = (norm(a), norm(b));
    a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len() as f64
}

pub fn phase_set(trials: &[Trial]) -> PhaseSet {
    let segs: Vec<Vec<Segment>> = trials
        .iter()
        .map(|t| {
            t.bounds
                .as_ref()
                .unwrap()
                .iter()
                .map(|b| Segment::linear(b[0], b[1]))
                .collect()
        })
        .collect();
    PhaseSet::build(
        trials,
        &segs,
        &PhaseParams::default(),
        &EmgParams::default(),
    )
    .unwrap()
}

pub fn axis(ps: &PhaseSet, ax: &str) -> AxisMetrics {
    let x = ps.var(ax).unwrap();
    let f = ps.var(&format!("f{ax}")).unwrap();
    let mf = mean(&f.mu);
    let sf = mean(&f.sigma);
    let f1 = div(mf.abs(), sf);
    let f2 = div(f1, range(&f.mu));
    let w_pos = div(range(&x.mu), mean(&x.sigma));
    let w_force = div(range(&f.mu), sf);
    let h = ps.mean_duration / (ps.points() - 1) as f64;
    let xd = deriv(&x.mu, h);
    let xdd = deriv(&xd, h);
    AxisMetrics {
        f1,
        f2,
        w_pos,
        w_force,
        q_k: q(&f.mu, &x.mu),
        q_b: q(&f.mu, &xd),
        q_m: q(&f.mu, &xdd),
        offset: mf,
    }
}

/// Eq. (11) for force axis `ax` between the first and last trial.
pub fn s_value(ps: &PhaseSet, ax: &str) -> f64 {
    let f = ps.var(&format!("f{ax}")).unwrap();
    let n = ps.trials.len();
    let a0 = ps.trial_activation[0].unwrap();
    let a1 = ps.trial_activation[n - 1].unwrap();
    (mean(&f.trial_mu[0]).abs() / a0) / (mean(&f.trial_mu[n - 1]).abs() / a1)
}

/// Per-trial force offsets of axis `ax`.
pub fn per_trial_offsets(ps: &PhaseSet, ax: &str) -> Vec<f64> {
    let f = ps.var(&format!("f{ax}")).unwrap();
    f.trial_mu.iter().map(|m| mean(m)).collect()
}
