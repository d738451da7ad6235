"""The racecar as a Box2D rigid body with Ackermann steering, actuator limits and tire friction.

Model (top view, body frame x forward, y left; base_link = rear axle centre):
- A box body (body_length x body_width, rear edge `body_rear_overhang` behind the rear axle) collides
  with the walls; its centre of mass lies on the x axis where it puts front_weight_fraction of the weight
  on the front axle.
- The front wheels steer with Ackermann geometry, so both agree with one virtual wheel at the front axle
  centre with the bicycle steering angle delta (`ackermann_angles` gives the two real angles); the rear
  wheels likewise act as one wheel at the rear axle centre.
- Each physics step, before `world.Step`: the servo slews delta towards the command (rate limit); the
  speed reference ramps towards the commanded speed (acceleration / braking limits); both axles drive and
  brake (the MIT racecar's chassis is four-wheel drive), sharing the longitudinal impulse that brings the
  forward speed to the reference in proportion to their loads, the front one along its steered wheels;
  then the lateral impulses at both axles that cancel their sideways velocity are solved together (2 x 2
  system). Every impulse is capped by Coulomb friction, tire_friction x axle load x dt, each axle sharing
  its budget between drive and grip, so the car slides when cornering or braking too hard.
- With enough grip the axles cannot slip sideways: the rear axle centre then drives a circle of radius
  wheelbase / tan(delta), the kinematic bicycle model.
"""
import math

import Box2D
import numpy as np

from project4.geometry import wrap_angle
from project4.sim.config import SimulatorConfig


def ackermann_angles(delta, wheelbase, track):
    """Left and right front wheel angles [rad] for bicycle steering angle delta [rad] (Ackermann geometry)."""
    if abs(delta) < 1e-9:
        return 0.0, 0.0
    radius = wheelbase / math.tan(delta)  # signed turn radius of the rear axle centre (left positive)
    return math.atan(wheelbase / (radius - track / 2.0)), math.atan(wheelbase / (radius + track / 2.0))


class Car:
    """The racecar body in a Box2D world; `control(target_speed, target_steering, ...)` once per step."""

    def __init__(self, world: Box2D.b2World, config: SimulatorConfig, pose):
        self.config = config
        c = config
        x, y, yaw = (float(v) for v in pose)
        self.body = world.CreateDynamicBody(position=(x, y), angle=yaw, bullet=True, allowSleep=False)
        box_x = c.body_length / 2.0 - c.body_rear_overhang     # box centre ahead of the rear axle [m]
        self.cx = c.front_weight_fraction * c.wheelbase        # centre of mass ahead of the rear axle [m]
        # Box2D keeps polygons apart by their skins (b2_polygonRadius each): shrink the car's core by both
        # skins so it touches a wall where its real outline does.
        skin = 2.0 * Box2D.b2_polygonRadius
        hx, hy = c.body_length / 2.0 - skin, c.body_width / 2.0 - skin
        self.body.CreatePolygonFixture(box=(hx, hy, (box_x, 0.0), 0.0), density=c.mass / (4.0 * hx * hy),
                                       friction=0.3, restitution=0.1)
        self.mass = self.body.mass
        # inertia of a uniform full-size box, moved to the centre of mass [kg m^2]
        self.inertia = (self.mass * (c.body_length ** 2 + c.body_width ** 2) / 12.0
                        + self.mass * (box_x - self.cx) ** 2)
        self.body.massData = Box2D.b2MassData(mass=self.mass, center=(self.cx, 0.0),
                                              I=self.inertia + self.mass * self.cx ** 2)  # about the origin
        g = c.gravity
        self.front_grip = c.tire_friction * c.front_weight_fraction * self.mass * g  # [N]
        self.rear_grip = c.tire_friction * (1.0 - c.front_weight_fraction) * self.mass * g
        self.steering = 0.0   # actual bicycle steering angle [rad]
        self.speed_ref = 0.0  # speed the motor controller tracks [m/s]

    def footprint(self):
        """(4, 2) corners [m] of the collision box in base_link (counter-clockwise from rear right)."""
        c = self.config
        x0, x1 = -c.body_rear_overhang, c.body_length - c.body_rear_overhang
        h = c.body_width / 2.0
        return np.array([[x0, -h], [x1, -h], [x1, h], [x0, h]])

    @property
    def pose(self):
        """(3,) base_link pose (x [m], y [m], yaw [rad]) in the world frame."""
        p = self.body.position
        return np.array([p[0], p[1], float(wrap_angle(self.body.angle))])

    def base_velocity(self):
        """(vx, vy, wz): base_link velocity [m/s] in the body frame and yaw rate [rad/s]."""
        u, s, w = self._com_velocity()
        return u, s - w * self.cx, w

    def _com_velocity(self):
        """(u, s, w): centre-of-mass velocity [m/s] in the body frame (forward, left) and yaw rate [rad/s]."""
        v = self.body.linearVelocity
        ca, sa = math.cos(self.body.angle), math.sin(self.body.angle)
        return ca * v[0] + sa * v[1], -sa * v[0] + ca * v[1], self.body.angularVelocity

    def set_pose(self, pose):
        """Move the car to world pose (x, y, yaw) at rest with straight wheels."""
        x, y, yaw = (float(v) for v in pose)
        self.body.transform = ((x, y), yaw)
        self.body.linearVelocity = (0.0, 0.0)
        self.body.angularVelocity = 0.0
        self.body.awake = True
        self.steering = 0.0
        self.speed_ref = 0.0

    def control(self, target_speed, target_steering, dt, accel=0.0, steering_rate=0.0):
        """Actuate for one step of dt [s]: servo, speed ramp, then friction-limited tire impulses.

        target_speed [m/s] and target_steering [rad] must already be within the limits; accel [m/s^2] and
        steering_rate [rad/s] > 0 lower the ramp rates below the configured maxima (0 = the maxima).
        """
        c = self.config
        rate = c.max_steering_rate if steering_rate <= 0 else min(steering_rate, c.max_steering_rate)
        step = rate * dt
        self.steering += min(max(target_steering - self.steering, -step), step)
        ref = self.speed_ref
        speeding_up = (target_speed > ref >= 0) or (target_speed < ref <= 0)
        limit = c.max_accel if speeding_up else c.max_decel
        if accel > 0:
            limit = min(limit, accel)
        self.speed_ref = ref + min(max(target_speed - ref, -limit * dt), limit * dt)

        b = self.body
        u, s, w = self._com_velocity()
        ca, sa = math.cos(b.angle), math.sin(b.angle)
        m, inv_m, inv_i = self.mass, 1.0 / self.mass, 1.0 / self.inertia
        cd, sd = math.cos(self.steering), math.sin(self.steering)
        rr, rf = -self.cx, c.wheelbase - self.cx
        # Drive and brake on both axles, split by load (rear along x, front along its wheels at (rf, 0)).
        rear_budget, front_budget = self.rear_grip * dt, self.front_grip * dt
        share = c.front_weight_fraction
        need = m * (self.speed_ref - u) / (1.0 - share + share * cd)    # total impulse for u -> speed_ref
        drive = min(max(need * (1.0 - share), -rear_budget), rear_budget)
        drive_f = min(max(need * share, -front_budget), front_budget)
        u += (drive + drive_f * cd) * inv_m
        s += drive_f * sd * inv_m
        w += rf * sd * drive_f * inv_i
        # Lateral constraints: rear point (-cx, 0), normal (0, 1); front point (L - cx, 0), normal
        # (-sin d, cos d). Jacobians J = [n_x, n_y, r x n].
        jr = (0.0, 1.0, rr)
        jf = (-sd, cd, rf * cd)
        vr = s + w * rr
        vf = -sd * u + cd * (s + w * rf)
        k_rr = inv_m + rr * rr * inv_i
        k_ff = (sd * sd + cd * cd) * inv_m + jf[2] * jf[2] * inv_i
        k_rf = cd * inv_m + rr * jf[2] * inv_i
        det = k_rr * k_ff - k_rf * k_rf
        lam_r = -(k_ff * vr - k_rf * vf) / det
        lam_f = -(k_rr * vf - k_rf * vr) / det
        cap_r = math.sqrt(max(rear_budget * rear_budget - drive * drive, 0.0))
        cap_f = math.sqrt(max(front_budget * front_budget - drive_f * drive_f, 0.0))
        if abs(lam_r) > cap_r or abs(lam_f) > cap_f:
            # Sliding: saturate the axle that exceeds its grip most, re-solve the other given it.
            if abs(lam_r) / max(cap_r, 1e-12) >= abs(lam_f) / max(cap_f, 1e-12):
                lam_r = math.copysign(cap_r, lam_r)
                lam_f = min(max(-(vf + k_rf * lam_r) / k_ff, -cap_f), cap_f)
            else:
                lam_f = math.copysign(cap_f, lam_f)
                lam_r = min(max(-(vr + k_rf * lam_f) / k_rr, -cap_r), cap_r)
        u += (jr[0] * lam_r + jf[0] * lam_f) * inv_m
        s += (jr[1] * lam_r + jf[1] * lam_f) * inv_m
        w += (jr[2] * lam_r + jf[2] * lam_f) * inv_i
        b.linearVelocity = (ca * u - sa * s, sa * u + ca * s)
        b.angularVelocity = w
