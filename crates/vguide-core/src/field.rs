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
