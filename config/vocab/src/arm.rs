//! Which arm a message's joint arrays describe. Every joint-carrying message has arrays of
//! [`MAX_JOINTS`] values, of which the first `joint_count` are the arm's joints in chain order
//! and the rest zero, and carries the arm's [`ArmIdentity`]: a process built for another arm
//! is refused with an [`ArmMismatch`] reason, never silently mis-mapped.

use core::fmt;

pub use crate::MAX_JOINTS;
use crate::codes::CodeError;

/// One value per joint, the first `joint_count` used.
pub type JointArray = [f64; MAX_JOINTS];

/// The joint count and the joint names (a 64-bit FNV-1a hash of them in chain order) of the
/// arm a process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ArmIdentity {
    /// Moving joints, 1..=[`MAX_JOINTS`].
    pub joint_count: u32,
    /// Hash of the joint names in chain order.
    pub names_hash: u64,
}

/// Why an [`ArmIdentity`] could not be built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointCountError {
    /// The number of joint names given.
    pub count: usize,
}

impl fmt::Display for JointCountError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} moving joints: lfd runs arms of 1 to {MAX_JOINTS} joints",
            self.count
        )
    }
}

impl std::error::Error for JointCountError {}

impl ArmIdentity {
    /// The identity of the arm with these joint names, root to tip.
    pub fn new<S: AsRef<str>>(joint_names: &[S]) -> Result<Self, JointCountError> {
        let count = joint_names.len();
        if !(1..=MAX_JOINTS).contains(&count) {
            return Err(JointCountError { count });
        }
        const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut h = OFFSET;
        for name in joint_names {
            // The terminator keeps ["ab", "c"] and ["a", "bc"] apart.
            for b in name.as_ref().bytes().chain(std::iter::once(0)) {
                h = (h ^ u64::from(b)).wrapping_mul(PRIME);
            }
        }
        Ok(Self {
            joint_count: count as u32,
            names_hash: h,
        })
    }

    /// How a peer's identity, as its message carries it, differs from this one.
    pub fn compare(&self, joint_count: u32, names_hash: u64) -> ArmMismatch {
        if joint_count != self.joint_count {
            ArmMismatch::JointCount
        } else if names_hash != self.names_hash {
            ArmMismatch::JointNames
        } else {
            ArmMismatch::None
        }
    }
}

/// How a peer's arm differs from a process's own (a `u32` code on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ArmMismatch {
    /// Same joint count and names.
    None = 0,
    /// Another number of joints.
    JointCount = 1,
    /// Same count, other joint names (or another order).
    JointNames = 2,
}

impl ArmMismatch {
    /// The wire code.
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// The name used in status output.
    pub const fn as_str(self) -> &'static str {
        match self {
            ArmMismatch::None => "none",
            ArmMismatch::JointCount => "joint-count",
            ArmMismatch::JointNames => "joint-names",
        }
    }
}

impl TryFrom<u32> for ArmMismatch {
    type Error = CodeError;
    fn try_from(code: u32) -> Result<Self, CodeError> {
        match code {
            0 => Ok(ArmMismatch::None),
            1 => Ok(ArmMismatch::JointCount),
            2 => Ok(ArmMismatch::JointNames),
            _ => Err(CodeError {
                enumeration: "ArmMismatch",
                code,
                max_code: 2,
            }),
        }
    }
}

impl fmt::Display for ArmMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An arm's `N` joint values as a message array (the unused tail zero).
pub fn to_wire<const N: usize>(v: &[f64; N]) -> JointArray {
    const { assert!(N >= 1 && N <= MAX_JOINTS) };
    let mut out = [0.0; MAX_JOINTS];
    out[..N].copy_from_slice(v);
    out
}

/// The first `N` values of a message array.
pub fn from_wire<const N: usize>(a: &JointArray) -> [f64; N] {
    const { assert!(N >= 1 && N <= MAX_JOINTS) };
    std::array::from_fn(|i| a[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_depends_on_count_names_and_order() {
        let a = ArmIdentity::new(&["j1", "j2", "j3"]).unwrap();
        assert_eq!(a.joint_count, 3);
        assert_eq!(a, ArmIdentity::new(&["j1", "j2", "j3"]).unwrap());
        let swapped = ArmIdentity::new(&["j2", "j1", "j3"]).unwrap();
        assert_eq!(
            a.compare(swapped.joint_count, swapped.names_hash),
            ArmMismatch::JointNames
        );
        let split = ArmIdentity::new(&["j1j", "2", "j3"]).unwrap();
        assert_ne!(a.names_hash, split.names_hash);
        let shorter = ArmIdentity::new(&["j1", "j2"]).unwrap();
        assert_eq!(
            a.compare(shorter.joint_count, shorter.names_hash),
            ArmMismatch::JointCount
        );
        assert_eq!(a.compare(3, a.names_hash), ArmMismatch::None);
    }

    #[test]
    fn joint_counts_outside_one_to_max_are_refused() {
        let none: [&str; 0] = [];
        assert_eq!(ArmIdentity::new(&none), Err(JointCountError { count: 0 }));
        let eight = ["a", "b", "c", "d", "e", "f", "g", "h"];
        let e = ArmIdentity::new(&eight).unwrap_err();
        assert_eq!(e.count, 8);
        assert!(e.to_string().contains("1 to 7"), "{e}");
    }

    #[test]
    fn wire_arrays_pad_with_zeros_and_round_trip() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let w = to_wire(&v);
        assert_eq!(w, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0]);
        assert_eq!(from_wire::<6>(&w), v);
    }

    #[test]
    fn mismatch_codes_round_trip() {
        for m in [
            ArmMismatch::None,
            ArmMismatch::JointCount,
            ArmMismatch::JointNames,
        ] {
            assert_eq!(ArmMismatch::try_from(m.code()), Ok(m));
        }
        assert!(ArmMismatch::try_from(3).is_err());
    }
}
