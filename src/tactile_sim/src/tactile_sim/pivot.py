"""The second grasp physics of the simulated lab, ``physics:=pivot`` (no ROS): quasi-static, the bar pivoting on
the table, a torsional spring sized by the contact, a limit surface with radial return and viscous creep.

It answers the same calls as `tactile_sim.physics.GraspPhysics` (both are `GraspModel`s: ``step``, ``state``,
``torque_limit``, ``force_limit``, ``steady_gel_angle``) with the same `PhysicsState`, and is built differently
in every part:

- **No inertia, no load ramp.** Every step is a static equilibrium of the bar (mass m, centre of gravity c,
  grasp s, d = c - s) under gravity, the grip and the table. The table holds the bar's heavy end (arm
  a = |e - s|, e = sign(d) L / 2) while its lower corner touches it:
  ``a sin(theta) - (h/2)(1 - cos(theta)) <= z`` (z the lift, h the bar's height). Hanging free, the bar turns
  to where the gel's torque balances gravity's, ``k theta_g = m g d cos(theta)`` (theta = theta_g + phi, phi the
  accumulated slip). When that angle is beyond the table's, the bar *pivots* on its end: its angle is the
  table's (geometry, not load), the gel twists with it, and the table carries ``N = (m g d cos(theta) -
  k theta_g) / (a cos(theta))``; the grip carries the rest of the weight, ``f = m g - N`` (`load_fraction` is
  f / m g). The end lifts off when N reaches 0.
- **A torsional spring sized by the contact.** A gel of shear modulus G and thickness t pressed over an a x b
  patch resists a twist with k = G J / t, J = a b (a^2 + b^2) / 12 its polar moment, and a shear with
  G a b / t: `GelSpec.torsional_stiffness` and `shear_stiffness` are those of the full Mini pad
  (18.6 x 13.9 mm) and scale with J and with the area (a low bar, a short contact twist more).
- **Limit surface with radial return.** Friction mu, grip force F on two contacts: ``f_max = 2 mu F``,
  ``tau_max = 2 mu F (3 pi / 16) r``, r = sqrt(a b / pi) (Hertzian pressure on the patch's equal-area disc).
  A load (f, tau) outside the ellipse ``(f / f_max)^2 + (tau / tau_max)^2 <= 1`` is brought back along its
  ray (tau / sqrt(u), f / sqrt(u)); once slipping the ellipse shrinks by `GelSpec.kinetic_ratio`.
- **Viscous creep, not Coulomb with inertia.** The torque beyond the limit turns the object under the gel at
  ``dphi/dt = (tau_demand - tau_lim) / b_r`` (b_r = `GelSpec.rotational_damping` x 10, N m s / rad), the
  force beyond it slides it at ``(f - f_lim) / b_t`` (b_t = `translational_damping` x 10); while the table
  holds the bar's angle the slip is what the geometry imposes. It sticks again when the demand falls back inside
  the (kinetic) ellipse; it drops after sliding the patch height + 1 cm.

Angles in radians, lengths in metres, forces in newtons, signs as `tactile_sim.physics`.
"""
import math

from tactile_sim.physics import GRAVITY, GraspModel, contact_patch

REFERENCE_PATCH = (0.0186, 0.0139)   # m, the GelSight Mini's full pad, where the GelSpec stiffnesses hold
CREEP_SCALE = 10.0                   # the GelSpec dampings (per dynamic slip) x this = the creep's viscosity


def polar_moment(length, height):
    """Polar moment of area of a length x height rectangle about its centre (m^4)."""
    return length * height * (length ** 2 + height ** 2) / 12.0


class PivotPhysics(GraspModel):
    """One grasp through a lift, quasi-static (see the module docstring). ``dt`` is the creep's time step."""

    def __init__(self, obj, gel, offset, force, dt=0.001):
        super(PivotPhysics, self).__init__(obj, gel, offset, force, dt)
        a, b = contact_patch(obj, gel)
        self.patch = (a, b)
        self.stiffness = gel.torsional_stiffness * polar_moment(a, b) / polar_moment(*REFERENCE_PATCH)
        self.shear_stiffness = gel.shear_stiffness * (a * b) / (REFERENCE_PATCH[0] * REFERENCE_PATCH[1])
        self.lever = (3.0 * math.pi / 16.0) * math.sqrt(a * b / math.pi)
        self.arm = obj.cog_offset - offset
        self.side = 1.0 if self.arm >= 0 else -1.0
        self.end_arm = abs(self.side * obj.length / 2 - offset)
        self._slipping = False

    def table_angle(self, lift):
        """Largest |angle| before the heavy end's lower corner touches the table at grasp lift ``lift``."""
        a, h = self.end_arm, self.obj.height
        if a <= 1e-6:
            return math.pi / 2

        def drop(theta):
            return a * math.sin(theta) - 0.5 * h * (1.0 - math.cos(theta))

        if lift <= 0.0:
            return 0.0
        top = math.atan2(a, 0.5 * h)   # drop(theta) is largest there
        if drop(top) <= lift:
            return math.pi / 2
        low, high = 0.0, top
        for _ in range(40):
            mid = 0.5 * (low + high)
            if drop(mid) < lift:
                low = mid
            else:
                high = mid
        return low

    def _hanging(self, slip, weight):
        """Gel twist at which the free-hanging bar is in equilibrium (fixed point; converges, k > 0)."""
        theta_g = 0.0
        for _ in range(30):
            theta_g = weight * self.arm * math.cos(theta_g + slip) / self.stiffness
        return theta_g

    def _integrate(self, h, lift, force):
        s, obj = self.state, self.obj
        s.time += h
        s.lift = lift
        if s.dropped:
            return
        weight = obj.mass * GRAVITY
        k = self.stiffness
        limit_angle = self.table_angle(lift) if lift > 0.0 else 0.0
        slip = s.slip_angle
        free = slip + self._hanging(slip, weight)
        if abs(free) > limit_angle:
            # Pivoting on the heavy end: the geometry sets the angle, the table carries the rest of the torque.
            theta = math.copysign(limit_angle, free)
            demand = k * (theta - slip)
            normal = max(0.0, (weight * self.arm * math.cos(theta) - demand) * self.side
                         / (self.end_arm * max(1e-6, math.cos(theta))))
            s.table_contact = lift > 0.0
        else:
            theta, normal = free, 0.0
            demand = k * (theta - slip)
            s.table_contact = False
        if lift <= 0.0:
            normal = weight   # still lying on the table
        carried = max(0.0, weight - normal)
        s.load_fraction = carried / weight
        s.torque = weight * self.arm * math.cos(theta) - normal * self.side * self.end_arm * math.cos(theta)

        ratio = self.gel.kinetic_ratio if self._slipping else 1.0
        tau_max, f_max = ratio * self.torque_limit(force), ratio * self.force_limit(force)
        usage = (carried / f_max) ** 2 + (demand / tau_max) ** 2
        scale = 1.0 / math.sqrt(usage) if usage > 1.0 else 1.0
        tau, f = demand * scale, carried * scale
        self._slipping = usage > 1.0
        s.rotating_slip = self._slipping and abs(demand - tau) > 1e-9
        s.translating_slip = self._slipping and carried - f > 1e-9

        if s.rotating_slip:
            if s.table_contact:
                # The table holds the angle: the gel gives way to it at once.
                slip = theta - tau / k
            else:
                rate = (demand - tau) / (self.gel.rotational_damping * CREEP_SCALE)
                slip += rate * h
                theta = slip + tau / k
                # Never past the table: the end stops it.
                next_limit = self.table_angle(lift)
                if abs(theta) > next_limit:
                    theta = math.copysign(next_limit, theta)
                    slip = theta - tau / k
        s.slip_angle = slip
        s.gel_angle = theta - slip
        s.object_angle = theta

        s.gel_shear = f / self.shear_stiffness
        if s.translating_slip:
            s.slip_translation += (carried - f) / (self.gel.translational_damping * CREEP_SCALE) * h
            if s.slip_translation > self.patch[1] + 0.01:
                s.dropped = True
