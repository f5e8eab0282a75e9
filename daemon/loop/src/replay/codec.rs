//! Little-endian byte encoding of the log's values: integers, `f64` by bit pattern (replay must
//! be exact), and the core's parameters field by field.
//!
//! Decoding builds each parameter struct with a struct literal, so a field added to a struct
//! without being added here is a compile error, not a silently default value.

use lfd_control::{CmacAxis, CmacParams, ControllerParams, FaultThresholds, SwitchingTerm};

use crate::JointVector;
use crate::codes::{CodeError, DaemonState, FaultReason};
use crate::core::CoreParams;
use crate::safety::SafetyLimits;
use crate::setpoints::SetpointLimits;

/// A read past the end, or a value that is not valid where it stands.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DecodeError {
    /// Fewer bytes left than the value needs.
    Truncated {
        /// Offset (within the decoded buffer) where the value starts.
        at: usize,
        /// Bytes the value needs.
        needed: usize,
    },
    /// A byte or code that no encoder writes there.
    Invalid {
        /// Offset (within the decoded buffer) of the value.
        at: usize,
        /// What it should have been.
        what: &'static str,
        /// The value found.
        value: u64,
    },
}

/// Appends values to a byte buffer.
#[derive(Debug, Default)]
pub struct Encoder {
    /// The bytes written so far.
    pub bytes: Vec<u8>,
}

impl Encoder {
    /// A `u8`.
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }
    /// A `u16`, little-endian.
    pub fn u16(&mut self, v: u16) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A `u32`, little-endian.
    pub fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A `u64`, little-endian.
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A `bool` as 0 or 1.
    pub fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
    /// An `f64` by its bit pattern.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// Each value of `v`.
    pub fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }
    /// A joint vector.
    pub fn joints<const N: usize>(&mut self, v: &JointVector<N>) {
        self.f64s(v.as_slice());
    }
    /// An answer: 0 for accepted/done, else the refusal's code (never 0 for either answer
    /// enumeration).
    pub fn answer<R: Copy + Into<u32>>(&mut self, r: Result<(), R>) {
        self.u32(r.err().map_or(0, Into::into));
    }
}

/// Reads values from a byte buffer, tracking the offset for errors.
#[derive(Debug)]
pub struct Decoder<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Decoder<'a> {
    /// Reads `bytes` from the start.
    pub fn new(bytes: &'a [u8]) -> Self {
        Decoder { bytes, at: 0 }
    }

    /// Offset of the next value.
    pub fn position(&self) -> usize {
        self.at
    }

    /// Whether everything was read.
    pub fn is_empty(&self) -> bool {
        self.at == self.bytes.len()
    }

    fn take<const K: usize>(&mut self) -> Result<[u8; K], DecodeError> {
        let end = self.at + K;
        let Some(slice) = self.bytes.get(self.at..end) else {
            return Err(DecodeError::Truncated {
                at: self.at,
                needed: K,
            });
        };
        self.at = end;
        Ok(slice.try_into().expect("slice of length K"))
    }

    /// A `u8`.
    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take::<1>()?[0])
    }
    /// A `u16`.
    pub fn u16(&mut self) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.take()?))
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    /// A `bool` (only 0 and 1 are valid).
    pub fn bool(&mut self) -> Result<bool, DecodeError> {
        let at = self.at;
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(DecodeError::Invalid {
                at,
                what: "a boolean (0 or 1)",
                value: u64::from(v),
            }),
        }
    }
    /// An `f64` from its bit pattern.
    pub fn f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// `K` values.
    pub fn f64s<const K: usize>(&mut self) -> Result<[f64; K], DecodeError> {
        let mut out = [0.0; K];
        for v in out.iter_mut() {
            *v = self.f64()?;
        }
        Ok(out)
    }
    /// A joint vector of `N` values.
    pub fn joints<const N: usize>(&mut self) -> Result<JointVector<N>, DecodeError> {
        Ok(JointVector::from(self.f64s::<N>()?))
    }
    /// A `usize` stored as `u64`.
    pub fn usize(&mut self) -> Result<usize, DecodeError> {
        let at = self.at;
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| DecodeError::Invalid {
            at,
            what: "a size",
            value: v,
        })
    }
    /// A code, checked by `decode`.
    pub fn code<T>(
        &mut self,
        what: &'static str,
        decode: impl Fn(u32) -> Result<T, CodeError>,
    ) -> Result<T, DecodeError> {
        let at = self.at;
        let v = self.u32()?;
        decode(v).map_err(|_| DecodeError::Invalid {
            at,
            what,
            value: u64::from(v),
        })
    }
    /// An answer written by [`Encoder::answer`]: 0 is `Ok`, any other code is decoded by
    /// `decode` as the refusal.
    pub fn answer<T>(
        &mut self,
        what: &'static str,
        decode: impl Fn(u32) -> Result<T, CodeError>,
    ) -> Result<Result<(), T>, DecodeError> {
        let at = self.at;
        match self.u32()? {
            0 => Ok(Ok(())),
            v => decode(v).map(Err).map_err(|_| DecodeError::Invalid {
                at,
                what,
                value: u64::from(v),
            }),
        }
    }
    /// A daemon state code.
    pub fn state(&mut self) -> Result<DaemonState, DecodeError> {
        self.code("a daemon state code", DaemonState::try_from)
    }
    /// A fault reason code.
    pub fn fault(&mut self) -> Result<FaultReason, DecodeError> {
        self.code("a fault reason code", FaultReason::try_from)
    }
}

fn encode_axes<const N: usize>(e: &mut Encoder, axes: &[CmacAxis; N]) {
    for a in axes {
        e.f64(a.low);
        e.f64(a.high);
        e.u32(a.cells);
    }
}

fn decode_axes<const N: usize>(d: &mut Decoder<'_>) -> Result<[CmacAxis; N], DecodeError> {
    let mut axes = [CmacAxis::new(0.0, 0.0, 0); N];
    for a in axes.iter_mut() {
        *a = CmacAxis {
            low: d.f64()?,
            high: d.f64()?,
            cells: d.u32()?,
        };
    }
    Ok(axes)
}

/// Encodes every field of `p` (`N` values per per-joint field; the joint count itself is the
/// header's).
pub fn encode_params<const N: usize>(e: &mut Encoder, p: &CoreParams<N>) {
    e.u64(p.period_ns);
    let c = &p.controller;
    for arr in [
        &c.k_e,
        &c.k_p1,
        &c.k_p2,
        &c.k_s,
        &c.k_b_rad,
        &c.gamma,
        &c.kappa,
        &c.dead_zone_rad_s,
        &c.effort_limit_nm,
    ] {
        e.f64s(arr);
    }
    match c.switching {
        SwitchingTerm::Sign => e.u8(0),
        SwitchingTerm::BoundaryLayer { width_rad_s } => {
            e.u8(1);
            e.f64(width_rad_s);
        }
    }
    e.f64(c.faults.error_fraction_of_bound);
    e.f64(c.faults.max_saturation_s);
    e.u64(c.cmac.layers as u64);
    e.u64(c.cmac.table_size as u64);
    encode_axes(e, &c.cmac.position_rad);
    encode_axes(e, &c.cmac.velocity_rad_s);
    encode_axes(e, &c.cmac.acceleration_rad_s2);
    e.f64(c.cmac.receptive_width);
    e.bool(c.learning);
    e.u64(p.safety.plant_timeout_ticks);
    e.u64(p.safety.setpoint_timeout_ticks);
    e.u32(p.safety.overrun_fault_streak);
    e.bool(p.safety.auto_reset);
    e.joints(&p.setpoint_limits.lower_rad);
    e.joints(&p.setpoint_limits.upper_rad);
    e.joints(&p.setpoint_limits.max_jump_rad);
    e.u64(p.setpoint_buffer as u64);
    e.f64(p.hold_decel_rad_s2);
}

/// Decodes what [`encode_params`] wrote for the same `N`.
pub fn decode_params<const N: usize>(d: &mut Decoder<'_>) -> Result<CoreParams<N>, DecodeError> {
    let period_ns = d.u64()?;
    let k_e = d.f64s()?;
    let k_p1 = d.f64s()?;
    let k_p2 = d.f64s()?;
    let k_s = d.f64s()?;
    let k_b_rad = d.f64s()?;
    let gamma = d.f64s()?;
    let kappa = d.f64s()?;
    let dead_zone_rad_s = d.f64s()?;
    let effort_limit_nm = d.f64s()?;
    let at = d.position();
    let switching = match d.u8()? {
        0 => SwitchingTerm::Sign,
        1 => SwitchingTerm::BoundaryLayer {
            width_rad_s: d.f64()?,
        },
        v => {
            return Err(DecodeError::Invalid {
                at,
                what: "a switching term (0 sign, 1 boundary layer)",
                value: u64::from(v),
            });
        }
    };
    let faults = FaultThresholds {
        error_fraction_of_bound: d.f64()?,
        max_saturation_s: d.f64()?,
    };
    let cmac = CmacParams {
        layers: d.usize()?,
        table_size: d.usize()?,
        position_rad: decode_axes(d)?,
        velocity_rad_s: decode_axes(d)?,
        acceleration_rad_s2: decode_axes(d)?,
        receptive_width: d.f64()?,
    };
    let controller = ControllerParams {
        k_e,
        k_p1,
        k_p2,
        k_s,
        k_b_rad,
        gamma,
        kappa,
        dead_zone_rad_s,
        switching,
        effort_limit_nm,
        faults,
        cmac,
        learning: d.bool()?,
    };
    let safety = SafetyLimits {
        plant_timeout_ticks: d.u64()?,
        setpoint_timeout_ticks: d.u64()?,
        overrun_fault_streak: d.u32()?,
        auto_reset: d.bool()?,
    };
    let setpoint_limits = SetpointLimits {
        lower_rad: d.joints()?,
        upper_rad: d.joints()?,
        max_jump_rad: d.joints()?,
    };
    Ok(CoreParams {
        period_ns,
        controller,
        safety,
        setpoint_limits,
        setpoint_buffer: d.usize()?,
        hold_decel_rad_s2: d.f64()?,
    })
}
