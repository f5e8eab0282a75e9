//! The CMAC neural network of eq. 24-25 and its update law, eq. 44.
//!
//! The input is q_r = [q_d, q̇_d, q̈_d] (3N dimensions, 21 for a 7-joint arm). A full Gaussian
//! grid over 21 dimensions is impossible, so this is Albus' CMAC: `layers` quantization grids,
//! each displaced by a different fraction of a cell along every axis; a point activates exactly
//! one cell per layer; the cell's integer coordinates are hashed into a fixed, preallocated
//! table of weight rows. The receptive-field value of an active cell is eq. 25 evaluated on
//! that cell's centre, B_k = exp(-Σ_i (x_i - b_ik)² / (2 a_i²)) with a_i = `receptive_width`
//! cell widths, and the output is Ŵᵀ B summed over the active cells only.
//!
//! The update law Ŵ̇ = -Γ(B e2ᵀ + κŴ) (eq. 44) is discretized by explicit Euler per joint
//! column j: Ŵ_j ← d_j Ŵ_j - Γ_j Δt B e2_j with d_j = 1 - Γ_j κ_j Δt. Its σ-modification term
//! would touch every weight every tick; instead each table slot keeps the adaptation step at
//! which it was last brought up to date, and the decay d_j^(steps since) is applied when the
//! slot is next read or written. That is the eager law exactly (up to rounding of the power),
//! at a per-tick cost proportional to the number of layers.

use nalgebra::SVector;

use crate::error::{ParamError, check, positive};

/// One input axis of the CMAC: the range it quantizes and how many cells cover that range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmacAxis {
    /// Lower end of the quantized range (inputs below are clamped to it).
    pub low: f64,
    /// Upper end of the quantized range (inputs above are clamped to it).
    pub high: f64,
    /// Number of cells per layer across `[low, high]`; the cell width is `(high - low) / cells`.
    pub cells: u32,
}

impl CmacAxis {
    /// An axis over `[low, high]` with `cells` cells per layer.
    pub const fn new(low: f64, high: f64, cells: u32) -> Self {
        Self { low, high, cells }
    }

    fn width(&self) -> f64 {
        (self.high - self.low) / f64::from(self.cells)
    }
}

/// The size and shape of a [`Cmac`]. `Copy`, so it can be reduced from config before the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmacParams<const N: usize> {
    /// Number of layers n_l (one active cell per layer; the approximation's resolution along an
    /// axis is the cell width divided by `layers`).
    pub layers: usize,
    /// Number of weight rows in the hashed table, preallocated.
    pub table_size: usize,
    /// Axes of the desired positions q_d, rad.
    pub position_rad: [CmacAxis; N],
    /// Axes of the desired velocities q̇_d, rad/s.
    pub velocity_rad_s: [CmacAxis; N],
    /// Axes of the desired accelerations q̈_d, rad/s².
    pub acceleration_rad_s2: [CmacAxis; N],
    /// Standard deviation a_i of eq. 25's Gaussian in cell widths (the same on every axis).
    pub receptive_width: f64,
}

/// Most layers a CMAC may have (the active-cell buffer is sized by it).
pub const MAX_LAYERS: usize = 256;
/// Most rows the weight table may have.
pub const MAX_TABLE_SIZE: usize = 1 << 26;

impl<const N: usize> CmacParams<N> {
    /// Default sizing from joint limits: positions over `[lower, upper]`, velocities over
    /// ±`velocity_limit`, accelerations over ±`acceleration_range`, with the default layer count,
    /// table size, cells per axis and receptive width.
    pub fn from_limits(
        lower_rad: [f64; N],
        upper_rad: [f64; N],
        velocity_limit_rad_s: [f64; N],
        acceleration_range_rad_s2: [f64; N],
    ) -> Self {
        Self {
            layers: 16,
            table_size: 1 << 14,
            position_rad: std::array::from_fn(|i| CmacAxis::new(lower_rad[i], upper_rad[i], 8)),
            velocity_rad_s: std::array::from_fn(|i| {
                CmacAxis::new(-velocity_limit_rad_s[i], velocity_limit_rad_s[i], 4)
            }),
            acceleration_rad_s2: std::array::from_fn(|i| {
                CmacAxis::new(
                    -acceleration_range_rad_s2[i],
                    acceleration_range_rad_s2[i],
                    4,
                )
            }),
            receptive_width: 1.0,
        }
    }

    /// The 3N axes in input order [q_d, q̇_d, q̈_d].
    fn axis(&self, i: usize) -> &CmacAxis {
        match i / N {
            0 => &self.position_rad[i],
            1 => &self.velocity_rad_s[i - N],
            _ => &self.acceleration_rad_s2[i - 2 * N],
        }
    }

    /// Checks every field; the error names the field, axis index and allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "cmac.layers",
            None,
            self.layers as f64,
            "an integer in 1..=256",
            |v| (1.0..=MAX_LAYERS as f64).contains(&v),
        )?;
        check(
            "cmac.table_size",
            None,
            self.table_size as f64,
            "an integer in layers..=2^26",
            |v| v >= self.layers as f64 && v <= MAX_TABLE_SIZE as f64,
        )?;
        check(
            "cmac.receptive_width",
            None,
            self.receptive_width,
            "finite and > 0 (cell widths)",
            positive,
        )?;
        for (name, axes) in [
            ("cmac.position_rad", &self.position_rad),
            ("cmac.velocity_rad_s", &self.velocity_rad_s),
            ("cmac.acceleration_rad_s2", &self.acceleration_rad_s2),
        ] {
            for (j, a) in axes.iter().enumerate() {
                check(name, Some(j), a.low, "low finite and < high", |v| {
                    v.is_finite() && a.high.is_finite() && v < a.high
                })?;
                check(name, Some(j), f64::from(a.cells), "cells >= 1", |v| {
                    v >= 1.0
                })?;
            }
        }
        Ok(())
    }
}

/// One active cell of the last evaluation: its table slot and receptive-field value B_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveCell {
    /// Row of the weight table this cell hashes to.
    pub slot: usize,
    /// Receptive-field value B_k (eq. 25) at the input, in (0, 1].
    pub b: f64,
}

/// The hashed, layered CMAC with lazily applied σ-modification.
#[derive(Debug, Clone)]
pub struct Cmac<const N: usize> {
    layers: usize,
    inputs: usize,
    /// Per input axis: low end, 1 / cell width, high end (clamp), flattened 3 per axis.
    axes: Vec<[f64; 3]>,
    /// Displacement of layer l along axis i in cells, at `l * inputs + i`.
    offsets: Vec<f64>,
    /// -1 / (2 a²) in cell units, the exponent's scale in eq. 25.
    exponent_scale: f64,
    /// Weight rows, stored as of adaptation step `stamps[slot]`.
    weights: Vec<[f64; N]>,
    /// The adaptation step each row was last brought up to date at.
    stamps: Vec<u64>,
    /// Active cells of the last evaluation (capacity `layers`, never grows).
    active: Vec<ActiveCell>,
    /// Scratch: each input's position in cell units (length 3N).
    scaled: Vec<f64>,
    /// Odd random multipliers of the cell hash: one for the layer, then one per input axis.
    hash_keys: Vec<u64>,
    /// Number of adaptation steps taken (the clock of the lazy decay).
    step: u64,
    /// Per-column decay factor d_j = 1 - Γ_j κ_j Δt of the current period.
    decay: [f64; N],
    /// The Γ, κ and Δt `decay` was computed for (a change re-bases every row once).
    decay_key: ([f64; N], [f64; N], f64),
    /// Whether `active` belongs to the current step (set by `evaluate`, cleared by `adapt`).
    evaluated: bool,
    /// Σ over rows of Ŵ_sj², per column, kept up to date by `adapt` in O(active cells): the
    /// eager decay scales every row, so the sum scales by d_j²; active rows add new² - old².
    sq_norms: [f64; N],
}

/// Adding 1.5·2^52 to |x| < 2^51 rounds x to an integer held in the low mantissa bits.
const ROUNDING_MAGIC: f64 = 6_755_399_441_055_744.0;

/// splitmix64's finalizer: a strong 64-bit mix for the cell hash.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl<const N: usize> Cmac<N> {
    /// Builds a CMAC with all weights zero. Allocates the table; nothing allocates afterwards.
    pub fn new(params: &CmacParams<N>) -> Result<Self, ParamError> {
        params.validate()?;
        let inputs = 3 * N;
        let layers = params.layers;
        let axes = (0..inputs)
            .map(|i| {
                let a = params.axis(i);
                [a.low, 1.0 / a.width(), a.high]
            })
            .collect();
        // Albus' displacement vectors: layer l is shifted along axis i by (l·(2i+1) mod L)/L
        // cells, so the layers' grids do not all line up on the diagonal.
        let offsets = (0..layers)
            .flat_map(|l| {
                (0..inputs).map(move |i| ((l * (2 * i + 1)) % layers) as f64 / layers as f64)
            })
            .collect();
        let a = params.receptive_width;
        Ok(Self {
            layers,
            inputs,
            axes,
            offsets,
            exponent_scale: -1.0 / (2.0 * a * a),
            weights: vec![[0.0; N]; params.table_size],
            stamps: vec![0; params.table_size],
            active: Vec::with_capacity(layers),
            scaled: vec![0.0; inputs],
            hash_keys: (0..=inputs as u64)
                .map(|i| mix64(0x6C66_645F_636D_6163 ^ i) | 1)
                .collect(),
            step: 0,
            decay: [1.0; N],
            decay_key: ([f64::NAN; N], [f64::NAN; N], f64::NAN),
            evaluated: false,
            sq_norms: [0.0; N],
        })
    }

    /// Number of layers (= active cells per evaluation).
    pub fn layers(&self) -> usize {
        self.layers
    }

    /// Number of rows in the weight table.
    pub fn table_size(&self) -> usize {
        self.weights.len()
    }

    /// Number of adaptation steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The active cells of the last [`evaluate`](Self::evaluate).
    pub fn active_cells(&self) -> &[ActiveCell] {
        &self.active
    }

    /// Input component `i` of q_r = [q_d, q̇_d, q̈_d].
    fn input(i: usize, q: &SVector<f64, N>, qd: &SVector<f64, N>, qdd: &SVector<f64, N>) -> f64 {
        match i / N {
            0 => q[i],
            1 => qd[i - N],
            _ => qdd[i - 2 * N],
        }
    }

    /// Decay factor d^Δ for `steps` adaptation steps, column `j`.
    fn decay_pow(&self, j: usize, steps: u64) -> f64 {
        let d = self.decay[j];
        match steps {
            0 => 1.0,
            1 => d,
            s if s <= i32::MAX as u64 => d.powi(s as i32),
            s => (s as f64 * d.ln()).exp(),
        }
    }

    /// Brings row `slot` up to the current step (applies the pending σ-decay).
    fn refresh(&mut self, slot: usize) {
        let behind = self.step - self.stamps[slot];
        if behind > 0 {
            let mut row = self.weights[slot];
            for (j, w) in row.iter_mut().enumerate() {
                *w *= self.decay_pow(j, behind);
            }
            self.weights[slot] = row;
            self.stamps[slot] = self.step;
        }
    }

    /// Activates one cell per layer for q_r = [q_d, q̇_d, q̈_d] and returns Ŵᵀ B (eq. 24).
    /// Inputs outside an axis' range are clamped to it. Allocation-free; the caller guarantees
    /// finite inputs (a NaN would clamp to the axis' low end, never reach a weight).
    pub fn evaluate(
        &mut self,
        q_d: &SVector<f64, N>,
        qdot_d: &SVector<f64, N>,
        qddot_d: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        // Each axis' position in cell units, shared by all layers. (Taking the buffer out of
        // `self` swaps in an empty Vec: no allocation.)
        let mut z = std::mem::take(&mut self.scaled);
        for (i, zi) in z.iter_mut().enumerate() {
            *zi = self.scaled_input(i, q_d, qdot_d, qddot_d);
        }
        self.active.clear();
        let mut out = SVector::<f64, N>::zeros();
        for l in 0..self.layers {
            let (slot, b) = self.locate(l, |i| z[i]);
            self.refresh(slot);
            let row = &self.weights[slot];
            for j in 0..N {
                out[j] += row[j] * b;
            }
            self.active.push(ActiveCell { slot, b });
        }
        self.scaled = z;
        self.evaluated = true;
        out
    }

    /// Axis `i` of q_r in cell units (clamped to the axis' range).
    #[inline]
    fn scaled_input(
        &self,
        i: usize,
        q_d: &SVector<f64, N>,
        qdot_d: &SVector<f64, N>,
        qddot_d: &SVector<f64, N>,
    ) -> f64 {
        let [low, inv_w, high] = self.axes[i];
        let x = Self::input(i, q_d, qdot_d, qddot_d).max(low).min(high);
        (x - low) * inv_w
    }

    /// The active cell of layer `l` for the scaled input `z` (axis i ↦ z(i)): its row and its
    /// Gaussian basis value.
    #[inline]
    fn locate(&self, l: usize, z: impl Fn(usize) -> f64) -> (usize, f64) {
        let offs = &self.offsets[l * self.inputs..(l + 1) * self.inputs];
        // Hash of the cell's integer coordinates: Σ c_i K_i with random odd keys (independent
        // multiplies, no serial chain), then a strong finalizer.
        let mut h = self.hash_keys[0].wrapping_mul(l as u64 + 1);
        let mut dist2 = 0.0;
        for (i, (oi, ki)) in offs.iter().zip(&self.hash_keys[1..]).enumerate() {
            // Cell index c = round(v - 1/2) (= floor(v) except on cell borders, where either
            // neighbour is a valid, deterministic choice) by the 1.5·2^52 rounding trick:
            // no float-int conversion, which is slow on baseline x86-64.
            let v = z(i) + oi;
            let t = (v - 0.5) + ROUNDING_MAGIC;
            let c = t.to_bits().wrapping_sub(ROUNDING_MAGIC.to_bits());
            let u = v - (t - ROUNDING_MAGIC) - 0.5; // offset from the cell centre, in [-1/2, 1/2]
            dist2 += u * u;
            h = h.wrapping_add(c.wrapping_mul(*ki));
        }
        // Lemire's range reduction: unbiased enough and no division.
        let slot = ((u128::from(mix64(h)) * self.weights.len() as u128) >> 64) as usize;
        (slot, (self.exponent_scale * dist2).exp())
    }

    /// Ŵᵀ B for q_r like [`evaluate`](Self::evaluate), bit for bit, without changing anything:
    /// no row is brought up to date (the pending decay is applied on the fly) and the active
    /// cells stay those of the last `evaluate`. It reads the rows `evaluate` would, so it warms
    /// the caches for it.
    pub fn evaluate_dry(
        &self,
        q_d: &SVector<f64, N>,
        qdot_d: &SVector<f64, N>,
        qddot_d: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        for l in 0..self.layers {
            let (slot, b) = self.locate(l, |i| self.scaled_input(i, q_d, qdot_d, qddot_d));
            for j in 0..N {
                out[j] += self.weight(slot, j) * b;
            }
        }
        out
    }

    /// One Euler step of eq. 44 on the cells activated by the last [`evaluate`](Self::evaluate):
    /// Ŵ_j ← (1 - Γ_j κ_j Δt) Ŵ_j - Γ_j Δt B e2_j, with the decay of untouched rows deferred.
    /// Does nothing if no evaluation preceded it in this step. A change of Γ, κ or Δt after the
    /// first step re-bases every row once (O(table_size)); a fixed-period loop never pays it.
    pub fn adapt(&mut self, e2: &SVector<f64, N>, gamma: &[f64; N], kappa: &[f64; N], dt_s: f64) {
        if !self.evaluated {
            return;
        }
        self.evaluated = false;
        if self.decay_key != (*gamma, *kappa, dt_s) {
            // Before the first step every row is current: no sweep in the first RT tick.
            if self.step > 0 {
                self.rebase();
            }
            self.decay = std::array::from_fn(|j| (1.0 - gamma[j] * kappa[j] * dt_s).max(0.0));
            self.decay_key = (*gamma, *kappa, dt_s);
        }
        let next = self.step + 1;
        for j in 0..N {
            self.sq_norms[j] *= self.decay[j] * self.decay[j];
        }
        for k in 0..self.active.len() {
            let ActiveCell { slot, b } = self.active[k];
            // A slot hit by two layers in one step decays once, like the eager law.
            if self.stamps[slot] == self.step {
                let row = &mut self.weights[slot];
                for j in 0..N {
                    row[j] *= self.decay[j];
                }
                self.stamps[slot] = next;
            }
            let row = &mut self.weights[slot];
            for j in 0..N {
                let old = row[j];
                row[j] = old - gamma[j] * dt_s * b * e2[j];
                self.sq_norms[j] += (row[j] - old) * (row[j] + old);
            }
        }
        self.step = next;
        // Rows not active this step stay stamped behind; `refresh` catches them up.
    }

    /// Brings every row to the current step (so the decay factor may change).
    fn rebase(&mut self) {
        for slot in 0..self.weights.len() {
            self.refresh(slot);
        }
    }

    /// Weight of row `slot`, column `j`, as of the current step.
    pub fn weight(&self, slot: usize, j: usize) -> f64 {
        self.weights[slot][j] * self.decay_pow(j, self.step - self.stamps[slot])
    }

    /// Euclidean norm of each column of Ŵ (Fig. 11f). Sweeps the whole table: not for the tick.
    pub fn column_norms(&self) -> SVector<f64, N> {
        let mut sq = SVector::<f64, N>::zeros();
        for slot in 0..self.weights.len() {
            for j in 0..N {
                let w = self.weight(slot, j);
                sq[j] += w * w;
            }
        }
        sq.map(f64::sqrt)
    }

    /// The column norms of Ŵ from a running sum of squares: O(N), allocation-free, so cheap
    /// enough to sample every tick; equal to [`column_norms`](Self::column_norms) up to rounding.
    pub fn column_norms_tracked(&self) -> SVector<f64, N> {
        SVector::from_fn(|j, _| self.sq_norms[j].max(0.0).sqrt())
    }

    /// Sets every weight to zero (keeps the allocation).
    pub fn clear(&mut self) {
        self.weights.fill([0.0; N]);
        self.stamps.fill(self.step);
        self.sq_norms = [0.0; N];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_prng::SplitMix64;

    fn params2() -> CmacParams<2> {
        CmacParams::from_limits([-2.0, -2.0], [2.0, 2.0], [3.0, 3.0], [10.0, 10.0])
    }

    fn vec2(a: f64, b: f64) -> SVector<f64, 2> {
        SVector::<f64, 2>::new(a, b)
    }

    #[test]
    fn one_cell_per_layer_and_b_in_unit_interval() {
        let mut c = Cmac::new(&params2()).unwrap();
        let mut rng = SplitMix64::new(1);
        for _ in 0..1000 {
            let q = vec2(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            let v = vec2(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            let y = c.evaluate(&q, &v, &v);
            assert_eq!(y, SVector::<f64, 2>::zeros());
            assert_eq!(c.active_cells().len(), 16);
            for a in c.active_cells() {
                assert!(a.b > 0.0 && a.b <= 1.0);
                assert!(a.slot < c.table_size());
            }
        }
    }

    #[test]
    fn nearby_inputs_share_most_cells_far_inputs_few() {
        let mut c = Cmac::new(&params2()).unwrap();
        let z = vec2(0.0, 0.0);
        c.evaluate(&vec2(0.3, 0.1), &z, &z);
        let a: Vec<usize> = c.active_cells().iter().map(|a| a.slot).collect();
        c.evaluate(&vec2(0.32, 0.1), &z, &z);
        let near = c
            .active_cells()
            .iter()
            .filter(|x| a.contains(&x.slot))
            .count();
        c.evaluate(&vec2(1.8, -1.5), &z, &z);
        let far = c
            .active_cells()
            .iter()
            .filter(|x| a.contains(&x.slot))
            .count();
        assert!(near >= 12, "near shares {near}");
        assert!(far <= 2, "far shares {far}");
    }

    /// Supervised learning with the update law (e2 := prediction error): the CMAC learns a
    /// smooth function of the input and its test error falls with training.
    #[test]
    fn learns_a_smooth_function() {
        let mut c = Cmac::new(&params2()).unwrap();
        let target = |q: &SVector<f64, 2>, v: &SVector<f64, 2>| {
            vec2(
                3.0 * (q[0]).sin() + 0.5 * v[1],
                2.0 * (q[0] * q[1]).cos() - 0.3 * v[0],
            )
        };
        let mut rng = SplitMix64::new(7);
        let test: Vec<_> = (0..300)
            .map(|_| {
                (
                    vec2(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)),
                    vec2(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)),
                )
            })
            .collect();
        let rms = |c: &mut Cmac<2>| {
            let z = SVector::zeros();
            let s: f64 = test
                .iter()
                .map(|(q, v)| (c.evaluate(q, v, &z) - target(q, v)).norm_squared())
                .sum();
            (s / test.len() as f64).sqrt()
        };
        let before = rms(&mut c);
        let mut errors = vec![before];
        let z = SVector::zeros();
        for _epoch in 0..4 {
            for _ in 0..20_000 {
                let q = vec2(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5));
                let v = vec2(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
                let e = c.evaluate(&q, &v, &z) - target(&q, &v);
                c.adapt(&e, &[20.0; 2], &[1e-4; 2], 1e-3);
            }
            errors.push(rms(&mut c));
        }
        for w in errors.windows(2) {
            assert!(w[1] < w[0], "error did not fall: {errors:?}");
        }
        assert!(
            errors[4] < 0.1 * before,
            "final error {errors:?} not 10x below start"
        );
    }

    /// The lazy σ-decay reproduces the eager law (every row decays every step).
    #[test]
    fn lazy_decay_equals_eager_reference() {
        let mut p = params2();
        p.table_size = 64; // small: forces hash collisions, also within one step
        let mut c = Cmac::new(&p).unwrap();
        let mut eager = vec![[0.0f64; 2]; p.table_size];
        let mut rng = SplitMix64::new(3);
        let gamma = [5.0, 2.0];
        let kappa = [3.0, 7.0];
        for step in 0..20_000 {
            // A period change half-way exercises the one-off re-basing.
            let dt = if step < 10_000 { 1e-3 } else { 2e-3 };
            // Jumpy input so rows sit idle for varying numbers of steps.
            let q = if step % 7 == 0 {
                vec2(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0))
            } else {
                vec2(0.5, -0.5)
            };
            let z = SVector::zeros();
            let y = c.evaluate(&q, &z, &z);
            let mut y_ref = [0.0; 2];
            for a in c.active_cells() {
                for j in 0..2 {
                    y_ref[j] += eager[a.slot][j] * a.b;
                }
            }
            for j in 0..2 {
                assert!((y[j] - y_ref[j]).abs() <= 1e-9 * (1.0 + y_ref[j].abs()));
            }
            let e2 = vec2(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            for row in eager.iter_mut() {
                for j in 0..2 {
                    row[j] *= 1.0 - gamma[j] * kappa[j] * dt;
                }
            }
            for a in c.active_cells() {
                for j in 0..2 {
                    eager[a.slot][j] -= gamma[j] * dt * a.b * e2[j];
                }
            }
            c.adapt(&e2, &gamma, &kappa, dt);
        }
        let mut norms = [0.0f64; 2];
        for (slot, row) in eager.iter().enumerate() {
            for j in 0..2 {
                assert!(
                    (c.weight(slot, j) - row[j]).abs() <= 1e-9 * (1.0 + row[j].abs()),
                    "slot {slot} col {j}: lazy {} eager {}",
                    c.weight(slot, j),
                    row[j]
                );
                norms[j] += row[j] * row[j];
            }
        }
        let n = c.column_norms();
        let tracked = c.column_norms_tracked();
        for j in 0..2 {
            assert!((n[j] - norms[j].sqrt()).abs() <= 1e-9);
            assert!((tracked[j] - n[j]).abs() <= 1e-9 * n[j]);
            assert!(n[j] > 0.0);
        }
    }

    /// Under an error that never goes away, σ-modification bounds every weight by
    /// |B e2| / κ (the fixed point of eq. 44), where plain gradient learning would grow linearly.
    #[test]
    fn weights_bounded_under_persistent_error() {
        let mut c = Cmac::new(&params2()).unwrap();
        let q = vec2(0.2, 0.4);
        let z = SVector::zeros();
        let e2 = vec2(0.5, -2.0);
        let kappa = [0.5, 0.5];
        let mut last = SVector::<f64, 2>::zeros();
        for _ in 0..200_000 {
            c.evaluate(&q, &z, &z);
            c.adapt(&e2, &[10.0, 10.0], &kappa, 1e-3);
        }
        c.evaluate(&q, &z, &z);
        for a in c.active_cells().to_vec() {
            for j in 0..2 {
                let bound = a.b * e2[j].abs() / kappa[j] * (1.0 + 1e-6);
                assert!(c.weight(a.slot, j).abs() <= bound * 2.0); // two layers may share a slot
            }
        }
        // Converged: another 1000 steps change nothing measurable.
        let n = c.column_norms();
        for _ in 0..1000 {
            c.evaluate(&q, &z, &z);
            c.adapt(&e2, &[10.0, 10.0], &kappa, 1e-3);
            last = c.column_norms();
        }
        assert!((last - n).norm() <= 1e-6 * n.norm());
        // Without σ-modification (κ → 0) the same error grows weights far past that bound.
        let mut free = Cmac::new(&params2()).unwrap();
        for _ in 0..200_000 {
            free.evaluate(&q, &z, &z);
            free.adapt(&e2, &[10.0, 10.0], &[0.0, 0.0], 1e-3);
        }
        assert!(free.column_norms().norm() > 100.0 * n.norm());
    }

    #[test]
    fn validation_names_the_field() {
        let mut p = params2();
        p.layers = 0;
        assert_eq!(Cmac::new(&p).unwrap_err().field, "cmac.layers");
        let mut p = params2();
        p.table_size = 4;
        assert_eq!(Cmac::new(&p).unwrap_err().field, "cmac.table_size");
        let mut p = params2();
        p.velocity_rad_s[1].low = 5.0;
        let e = Cmac::new(&p).unwrap_err();
        assert_eq!((e.field, e.joint), ("cmac.velocity_rad_s", Some(1)));
        let mut p = params2();
        p.acceleration_rad_s2[0].cells = 0;
        let e = Cmac::new(&p).unwrap_err();
        assert_eq!((e.field, e.joint), ("cmac.acceleration_rad_s2", Some(0)));
        let mut p = params2();
        p.receptive_width = f64::NAN;
        assert_eq!(Cmac::new(&p).unwrap_err().field, "cmac.receptive_width");
    }
}
