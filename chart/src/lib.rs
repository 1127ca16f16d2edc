//! The chart of a metric: how its four coordinates map to the Cartesian coordinates of a
//! scene (camera position and axes, escape sphere, sky directions).
//!
//! One type, shared by the computer-algebra system (which reads it from a metric file's
//! `chart` statement or infers it from the coordinate names) and by the generated kernels
//! (whose `CHART` constant and `Spacetime::chart` return it), so the two cannot disagree.
#![no_std]
#![warn(missing_docs)]

/// How a metric's coordinates relate to the Cartesian scene.
///
/// Every chart's first coordinate is the time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Chart {
    /// `(t, x, y, z)`: the scene's Cartesian coordinates themselves.
    #[default]
    Cartesian,
    /// `(t, r, θ, φ)`: `x = r sin θ cos φ`, `y = r sin θ sin φ`, `z = r cos θ`, with `θ` the
    /// polar angle from +z.
    Spherical,
}

impl Chart {
    /// The chart's name in a metric file's `chart` statement.
    pub fn name(self) -> &'static str {
        match self {
            Chart::Cartesian => "cartesian",
            Chart::Spherical => "spherical",
        }
    }

    /// The chart named `name` in a `chart` statement, if there is one.
    pub fn from_name(name: &str) -> Option<Chart> {
        match name {
            "cartesian" => Some(Chart::Cartesian),
            "spherical" => Some(Chart::Spherical),
            _ => None,
        }
    }

    /// The chart a metric file without a `chart` statement is in, from its coordinate names:
    /// [`Chart::Spherical`] for four coordinates whose last two are `theta` and `phi` (`t r
    /// theta phi`, `t l theta phi`, `v r theta phi`: any names for the time and the radius),
    /// [`Chart::Cartesian`] otherwise (`t x y z` and everything else).
    pub fn default_for<S: AsRef<str>>(coordinates: &[S]) -> Chart {
        match coordinates {
            [_, _, theta, phi] if theta.as_ref() == "theta" && phi.as_ref() == "phi" => {
                Chart::Spherical
            }
            _ => Chart::Cartesian,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Chart;

    #[test]
    fn names_round_trip_and_defaults_follow_the_coordinate_names() {
        for c in [Chart::Cartesian, Chart::Spherical] {
            assert_eq!(Chart::from_name(c.name()), Some(c));
        }
        assert_eq!(Chart::from_name("polar"), None);
        assert_eq!(
            Chart::default_for(&["t", "r", "theta", "phi"]),
            Chart::Spherical
        );
        assert_eq!(
            Chart::default_for(&["v", "l", "theta", "phi"]),
            Chart::Spherical
        );
        assert_eq!(Chart::default_for(&["t", "x", "y", "z"]), Chart::Cartesian);
        assert_eq!(Chart::default_for(&["t", "theta", "phi"]), Chart::Cartesian);
    }
}
