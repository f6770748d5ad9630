//! The guidance field of method §2: preferred direction `δ_d` and desired speed `v_d` at a
//! tool point.

use nalgebra::Unit;

use crate::error::{CoreResult, non_negative};
use crate::path::{Curve, Locator, Path, Point, Projection, Vector};
use crate::pause::PauseSchedule;
use crate::speed::{CircleSinusoid, SpeedProfile};

/// Below this `|δ_r|` the preferred direction falls back to the tangent.
const MIN_DIRECTION_NORM: f64 = 1e-9;

/// A path with its speed profile and the correction gain.
///
/// ```
/// use vguide_core::field::GuidanceField;
/// use vguide_core::path::{LineSegment, Point, Projection, Curve};
/// use vguide_core::speed::SpeedProfile;
/// let line = LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0)).unwrap();
/// let field = GuidanceField::new(line.into(), SpeedProfile::constant(0.1).unwrap(), 10.0, 0.0).unwrap();
/// let x = Point::new(0.5, 0.1, 0.0);
/// let sample = field.evaluate(&x, &field.path().nearest(&x));
/// // δ_r = δ_t + k_c δ_c = (1, -1, 0): the preferred direction points back to the path.
/// assert!((sample.direction.y + std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
/// assert_eq!(sample.desired_speed, 0.1);
/// ```
#[derive(Debug, Clone)]
pub struct GuidanceField {
    path: Path,
    speed: SpeedProfile,
    /// `speed` from a projection's angle, where the path is a circle and `speed` a
    /// sinusoid of one cycle round it.
    speed_on_circle: Option<CircleSinusoid>,
    correction_gain_per_m: f64,
    end_ramp_m: f64,
    pauses: PauseSchedule,
}

/// The field evaluated at one tool point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    /// Tracked arclength `s*`, m.
    pub s: f64,
    /// The path point `P(s*)`, m.
    pub nearest: Point,
    /// Unit tangent `δ_t` at `s*`.
    pub tangent: Unit<Vector>,
    /// Correction `δ_c = P(s*) − x`, m.
    pub correction: Vector,
    /// Preferred direction `δ_d = δ_r / |δ_r|`.
    pub direction: Unit<Vector>,
    /// Desired speed `v_d = v(s*)` times the push factor, m/s.
    pub desired_speed: f64,
    /// 1 inside the path, falling linearly to 0 over the end ramp of an open path, and 0
    /// during a demonstrated pause's dwell ([`crate::pause`]); fixtures scale any push by it,
    /// so that nothing pushes past the end or through a pause.
    pub push_factor: f64,
}

impl FieldSample {
    /// The desired velocity `u_d = v_d δ_d`, m/s.
    pub fn desired_velocity(&self) -> Vector {
        self.direction.as_ref() * self.desired_speed
    }
}

impl GuidanceField {
    /// A field over `path` with `speed`, correction gain `k_c` (1/m, `>= 0`) and, for open
    /// paths, an end ramp over which the desired speed falls to zero (m, `>= 0`).
    pub fn new(
        path: Path,
        speed: SpeedProfile,
        correction_gain_per_m: f64,
        end_ramp_m: f64,
    ) -> CoreResult<Self> {
        non_negative("k_c", correction_gain_per_m)?;
        non_negative("end_ramp", end_ramp_m)?;
        let speed_on_circle = match &path {
            Path::Circle(circle) => CircleSinusoid::on_circle(&speed, circle.length()),
            _ => None,
        };
        Ok(Self {
            path,
            speed,
            speed_on_circle,
            correction_gain_per_m,
            end_ramp_m,
            pauses: PauseSchedule::empty(),
        })
    }

    /// The same field with demonstrated pauses ([`crate::pause`]).
    pub fn with_pauses(mut self, pauses: PauseSchedule) -> Self {
        self.pauses = pauses;
        self
    }

    /// The demonstrated pauses.
    pub fn pauses(&self) -> &PauseSchedule {
        &self.pauses
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The speed profile.
    pub fn speed_profile(&self) -> &SpeedProfile {
        &self.speed
    }

    /// The correction gain `k_c`, 1/m.
    pub fn correction_gain(&self) -> f64 {
        self.correction_gain_per_m
    }

    /// The factor that scales desired speed and pushes near the end of an open path.
    pub fn end_factor(&self, s: f64) -> f64 {
        self.end_factor_on(&self.path, s)
    }

    /// [`GuidanceField::end_factor`] with the field's own path given as its shape (see
    /// [`GuidanceField::evaluate_on`]).
    fn end_factor_on<C: Curve + ?Sized>(&self, path: &C, s: f64) -> f64 {
        if path.is_closed() {
            return 1.0;
        }
        let remaining = path.length() - s;
        if self.end_ramp_m > 0.0 {
            (remaining / self.end_ramp_m).clamp(0.0, 1.0)
        } else if remaining > 0.0 {
            1.0
        } else {
            0.0
        }
    }

    /// Evaluates the field at tool point `x`, given its (tracked) projection.
    pub fn evaluate(&self, x: &Point, projection: &Projection) -> FieldSample {
        self.evaluate_on(&self.path, x, projection)
    }

    /// [`GuidanceField::evaluate`] with the field's own path handed in as the shape it
    /// holds (`path` must be that shape, [`Path`]'s variant resolved): the servo tick
    /// resolves it once, so that the calls on the path inline for that shape.
    pub(crate) fn evaluate_on<C: Curve + ?Sized>(
        &self,
        path: &C,
        x: &Point,
        projection: &Projection,
    ) -> FieldSample {
        let s = projection.s;
        let tangent = path.tangent_at(projection);
        let correction = projection.point - x;
        // Only the correction's part across the tangent steers. Inside a smooth path the
        // correction is already across it; past the end of an open path (or near a
        // polyline vertex) it is not, and used whole it would shrink δ_r through zero at
        // 1/k_c beyond the end and flip δ_d back and forth there.
        let steering = correction - tangent.as_ref() * correction.dot(&tangent);
        let raw = tangent.as_ref() + steering * self.correction_gain_per_m;
        let norm = raw.norm();
        let beyond_end = !path.is_closed()
            && s >= path.length()
            && correction.dot(&tangent) < 0.0
            && correction.norm() >= MIN_DIRECTION_NORM;
        let direction = if beyond_end {
            // Past the end of an open path the way to go is back to the end: moving on
            // is then "backwards" for every fixture (resisted), and coming back is not.
            Unit::new_normalize(correction)
        } else if norm < MIN_DIRECTION_NORM {
            tangent
        } else {
            // One division, not one per coordinate.
            Unit::new_unchecked(raw * (1.0 / norm))
        };
        let push_factor = self.end_factor_on(path, s);
        FieldSample {
            s,
            nearest: projection.point,
            tangent,
            correction,
            direction,
            desired_speed: self.speed_at(projection) * push_factor,
            push_factor,
        }
    }

    /// The profile's speed at a projection: a constant's own, from its angle on a circle
    /// with a sinusoid of one cycle round it ([`CircleSinusoid`]), else looked up at its `s`.
    fn speed_at(&self, projection: &Projection) -> f64 {
        // A constant profile's speed without the call to the general lookup (about 20
        // instructions a tick).
        if let SpeedProfile::Constant { speed } = self.speed {
            return speed;
        }
        match (&self.speed_on_circle, projection.locator) {
            (Some(on_circle), Locator::Angle { s, cos, sin }) if s == projection.s => {
                on_circle.at_angle(cos, sin)
            }
            // A guide recorded as one table of samples has a speed entry per vertex: the
            // segment the projection found is where the speed table's lookup starts.
            (_, Locator::Segment(mut i)) => self.speed.at_hinted(projection.s, &mut i),
            _ => self.speed.at(projection.s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::GuidanceField;
    use crate::path::{Circle, Curve, LineSegment, Locator, Point, Vector};
    use crate::speed::SpeedProfile;

    /// A field along the unit line on x, with `k_c` and an end ramp.
    fn line_field(k_c: f64, end_ramp_m: f64) -> GuidanceField {
        let line = LineSegment::new(Point::origin(), Point::new(1.0, 0.0, 0.0)).unwrap();
        let speed = SpeedProfile::constant(0.1).unwrap();
        GuidanceField::new(line.into(), speed, k_c, end_ramp_m).unwrap()
    }

    /// The preferred direction at `x`, from the path's own nearest point.
    fn direction_at(field: &GuidanceField, x: Point) -> Vector {
        let projection = field.path().nearest(&x);
        field.evaluate(&x, &projection).direction.into_inner()
    }

    fn close(a: Vector, b: Vector) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn the_end_factor_falls_over_the_ramp_and_is_zero_from_the_end_on() {
        let ramped = line_field(10.0, 0.2);
        assert_eq!(ramped.correction_gain(), 10.0);
        assert_eq!(ramped.end_factor(0.5), 1.0);
        // 0.1 m of a 0.2 m ramp left: half.
        assert!((ramped.end_factor(0.9) - 0.5).abs() < 1e-12);
        assert_eq!(ramped.end_factor(1.0), 0.0);
        assert_eq!(ramped.end_factor(1.3), 0.0);
        // Without a ramp the factor steps from 1 to 0 at the end itself, where the ramp's
        // form would be 0 / 0.
        let stepped = line_field(10.0, 0.0);
        assert_eq!(stepped.end_factor(0.999), 1.0);
        assert_eq!(stepped.end_factor(1.0), 0.0);
        assert_eq!(stepped.end_factor(1.5), 0.0);
        // A closed path has no end.
        let circle = Circle::new(Point::origin(), 0.05, Vector::z()).unwrap();
        let speed = SpeedProfile::constant(0.1).unwrap();
        let closed = GuidanceField::new(circle.into(), speed, 10.0, 0.2).unwrap();
        assert_eq!(closed.end_factor(closed.path().length()), 1.0);
    }

    #[test]
    fn before_the_start_only_the_correction_across_the_tangent_steers() {
        // Nearest is the start, so δ_c = (0.1, −0.05, 0) has a part along δ_t = x̂: only
        // its part across steers, δ_r = x̂ + 10 (0, −0.05, 0) = (1, −0.5, 0).
        let field = line_field(10.0, 0.0);
        let direction = direction_at(&field, Point::new(-0.1, 0.05, 0.0));
        let expected = Vector::new(1.0, -0.5, 0.0) / 1.25f64.sqrt();
        assert!(close(direction, expected), "{direction:?}");
    }

    #[test]
    fn beside_the_end_the_direction_keeps_the_tangent_and_past_it_points_back() {
        let field = line_field(10.0, 0.0);
        // At s = L with δ_c across δ_t (their dot exactly 0) the point is not past the
        // end: δ_r = x̂ + 10 (0, −0.1, 0).
        let beside = direction_at(&field, Point::new(1.0, 0.1, 0.0));
        let expected = Vector::new(1.0, -1.0, 0.0) / 2f64.sqrt();
        assert!(close(beside, expected), "{beside:?}");
        // Past the end the way to go is straight back to the end point.
        let past = direction_at(&field, Point::new(1.1, 0.1, 0.0));
        let back = Vector::new(-1.0, -1.0, 0.0) / 2f64.sqrt();
        assert!(close(past, back), "{past:?}");
    }

    /// A sinusoid of one cycle round a 5 cm circle, 0.1 ± 0.05 m/s, phase 0.7.
    fn circle_sinusoid_field() -> GuidanceField {
        let circle = Circle::new(Point::origin(), 0.05, Vector::z()).unwrap();
        let length = circle.length();
        let speed = SpeedProfile::sinusoid(0.1, 0.05, 1.0, 0.7, length).unwrap();
        GuidanceField::new(circle.into(), speed, 10.0, 0.0).unwrap()
    }

    #[test]
    fn on_a_circle_a_sinusoid_of_one_cycle_is_read_off_the_projections_angle() {
        let field = circle_sinusoid_field();
        for k in 0..16 {
            let angle = 0.4 * f64::from(k);
            let x = Point::new(0.051 * angle.cos(), 0.051 * angle.sin(), 0.0);
            let p = field.path().nearest(&x);
            let Locator::Angle { cos, sin, .. } = p.locator else {
                panic!("a circle's projection carries its angle: {p:?}");
            };
            // v = mean + amplitude cos(θ + φ), with cos(θ + φ) from the angle's phasor.
            let from_angle = 0.1 + 0.05 * (cos * 0.7f64.cos() - sin * 0.7f64.sin());
            let speed = field.evaluate(&x, &p).desired_speed;
            assert_eq!(speed, from_angle, "angle {angle}");
            // The general lookup, a cosine of `2π s / L + φ`, agrees to rounding (here it
            // differs in the last bits at some of these angles, which is how the exact
            // test above tells the two forms apart).
            let general = field.speed_profile().at(p.s);
            assert!((speed - general).abs() < 1e-15, "angle {angle}");
        }
    }

    #[test]
    fn a_projection_moved_off_its_angle_is_looked_up_at_its_arclength() {
        let field = circle_sinusoid_field();
        let x = Point::new(0.051, 0.0, 0.0);
        let mut p = field.path().nearest(&x);
        // The locator still holds angle 0; the speed must follow `s`, a quarter round.
        p.s = field.path().length() / 4.0;
        let speed = field.evaluate(&x, &p).desired_speed;
        let expected = 0.1 + 0.05 * (std::f64::consts::FRAC_PI_2 + 0.7).cos();
        assert!(
            (speed - expected).abs() < 1e-12,
            "{speed} against {expected}"
        );
    }
}
