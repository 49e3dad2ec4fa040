//! One gradient evaluation of a colour model on one sample: forward every frame (in parallel), the loss
//! over the chosen focal planes, reverse every frame (in parallel), gradients of s and b.

use rayon::prelude::*;

use super::fft::Real;
use super::loss::plane_loss;
use super::model::{ColourModel, Params, Sample};

/// One frame's (dL/ds, dL/db) per layer.
type FrameGrads = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// Loss and gradients (same layout as [`Params`]).
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The loss (mean over the chosen planes).
    pub loss: f64,
    /// dL/ds.
    pub gs: Vec<f64>,
    /// dL/db.
    pub gb: Vec<f64>,
}

/// The loss of `sample` at `planes` (indices into the model's planes) and its gradient.
pub fn evaluate<T: Real>(model: &ColourModel<T>, sample: &Sample, params: &Params, planes: &[usize]) -> Evaluation {
    let n = model.pixels();
    let frames = model.frames;
    let states: Vec<_> = (0..frames).into_par_iter().map(|t| model.forward_frame(sample, params, t, planes)).collect();
    let mut loss = 0.0;
    let mut d_intensity = Vec::with_capacity(planes.len());
    for (k, &j) in planes.iter().enumerate() {
        let mut intensity = vec![0.0; n];
        for st in &states {
            intensity.iter_mut().zip(&st.fields[k]).for_each(|(i, v)| *i += v.norm_sqr() / frames as f64);
        }
        let (l, mut d) = plane_loss(&intensity, &sample.targets[j], planes.len());
        loss += l;
        d.iter_mut().for_each(|v| *v /= frames as f64);
        d_intensity.push(d);
    }
    let grads: Vec<FrameGrads> = states
        .par_iter()
        .enumerate()
        .map(|(t, st)| {
            let mut gs = vec![vec![0.0; n]; model.layers];
            let mut gb = vec![vec![0.0; n]; model.layers];
            model.backward_frame(sample, st, planes, &d_intensity, t, &mut gs, &mut gb);
            (gs, gb)
        })
        .collect();
    let mut gs = vec![0.0; params.s.len()];
    let mut gb = vec![0.0; params.b.len()];
    for (t, (s, b)) in grads.into_iter().enumerate() {
        for l in 0..model.layers {
            let o = (l * frames + t) * n;
            gs[o..o + n].copy_from_slice(&s[l]);
            gb[o..o + n].copy_from_slice(&b[l]);
        }
    }
    Evaluation { loss, gs, gb }
}

/// The loss alone (for finite differences and validation).
pub fn loss_only<T: Real>(model: &ColourModel<T>, sample: &Sample, params: &Params, planes: &[usize]) -> f64 {
    let stack = model.focal_stack(sample, params, planes);
    stack.iter().zip(planes).map(|(i, &j)| plane_loss(i, &sample.targets[j], planes.len()).0).sum()
}
