//! The scene: the container the disks live in and the openings in its base.
//!
//! Today the container is the paper's box: a flat base at `y = 0` and two vertical walls
//! at `x = 0` and `x = width`. The openings are the gaps in the base a discharge opens
//! (`docs/reference/model.md`, "Discharge"). A [`Scene`] is what crosses from Python
//! (`granjam.Scene`) as one value; the kernels take what they need of it.

use crate::discharge::Opening;
use crate::error::{Error, Result};
use crate::packing::check_width;

/// A container and the openings in its base.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Width of the box, in diameters (walls at `x = 0` and `x = width`).
    pub width: f64,
    /// Openings in the base, left to right, not overlapping.
    pub openings: Vec<Opening>,
}

impl Scene {
    /// The closed box of width `width`.
    pub fn closed_box(width: f64) -> Scene {
        Scene { width, openings: Vec::new() }
    }

    /// Checks the scene: a valid width, every opening on the base, openings left to
    /// right and not overlapping.
    pub fn check(&self) -> Result<()> {
        check_width(self.width)?;
        for opening in &self.openings {
            opening.check(self.width)?;
        }
        for pair in self.openings.windows(2) {
            let (a, b) = (pair[0].interval(), pair[1].interval());
            if b.0 <= a.1 {
                return Err(Error::InvalidParameter(format!(
                    "openings must be listed left to right and must not overlap: [{}, {}] and [{}, {}]",
                    a.0, a.1, b.0, b.1
                )));
            }
        }
        Ok(())
    }

    /// The scene's one opening; a closed box, or several openings, are an error (a
    /// discharge through several openings at once is not modelled yet).
    pub fn single_opening(&self) -> Result<Opening> {
        match self.openings.as_slice() {
            [one] => Ok(*one),
            [] => Err(Error::InvalidParameter("a discharge needs an opening in the base; the scene has none".into())),
            several => Err(Error::InvalidParameter(format!(
                "a discharge through {} openings at once is not supported; give one opening",
                several.len()
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opening(aperture: f64, center: f64) -> Opening {
        Opening { aperture, center }
    }

    #[test]
    fn a_box_with_openings_checks() {
        let scene = Scene { width: 24.78, openings: vec![opening(2.0, 5.0), opening(2.5, 12.39)] };
        scene.check().unwrap();
        assert!(scene.single_opening().is_err());
        assert!(Scene::closed_box(10.0).single_opening().unwrap_err().to_string().contains("none"));
    }

    #[test]
    fn overlapping_or_unordered_openings_are_refused() {
        for openings in [vec![opening(2.0, 5.0), opening(2.0, 6.0)], vec![opening(2.0, 12.0), opening(2.0, 5.0)]] {
            let message = Scene { width: 24.78, openings }.check().unwrap_err().to_string();
            assert!(message.contains("overlap"), "{message}");
        }
        assert!(Scene { width: 24.78, openings: vec![opening(2.0, 30.0)] }.check().is_err());
        assert!(Scene::closed_box(0.5).check().is_err());
    }
}
