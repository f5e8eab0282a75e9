//! The pick-and-place demonstrations shipped with lfd (recorded in Baxter's base frame),
//! placed where the configured robot can do them.

use lfd_config::DemonstrationPlacement;
use lfd_motion::MotionError;
use lfd_motion::demo::Demo;

/// The shipped demonstrations, each sample moved by `placement` (the identity for the
/// Baxter presets; see `[client.demonstrations]`).
pub fn shipped_demonstrations(
    placement: &DemonstrationPlacement,
) -> Result<Vec<Demo>, MotionError> {
    lfd_config::SHIPPED_DEMOS
        .iter()
        .map(|(name, text)| {
            let demo = Demo::parse_csv(name, text)?;
            demo.placed(|p| placement.place(p))
                .ok_or(MotionError::InvalidParam {
                    field: "shipped demonstration axes",
                    value: demo.axes.len() as f64,
                    allowed: "exactly x, y, z",
                })
        })
        .collect()
}
