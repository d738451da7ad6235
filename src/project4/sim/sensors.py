"""Proprioceptive sensors of the simulated racecar: rear wheel encoders and a planar IMU.

Both take the car's true motion once per physics step (or per reading) and a `np.random.Generator`.
"""
import math

import numpy as np

WHEEL_NAMES = ('rear_left_wheel', 'rear_right_wheel')


class WheelEncoders:
    """Rear left/right wheel encoders.

    The true wheel rotation is integrated every physics step from the rear axle's forward speed v and the
    yaw rate w: left/right wheel rates (v -/+ w track / 2) / radius [rad/s], each step scaled by
    (1 + slip_std * N(0, 1)) (slip, tire deformation). A reading gives the cumulative angle [rad] quantized
    to whole ticks (floor(angle / q) * q with q = 2 pi / ticks_per_rev) and the current wheel rates [rad/s]
    plus Gaussian noise.
    """

    def __init__(self, track, wheel_radius, ticks_per_rev, slip_std, velocity_noise_std, rng):
        self.half_track = track / 2.0
        self.radius = wheel_radius
        self.quantum = 2.0 * math.pi / ticks_per_rev
        self.slip_std = slip_std
        self.velocity_noise_std = velocity_noise_std
        self.rng = rng
        self.angle = np.zeros(2)  # true cumulative wheel angles [rad]
        self.rate = np.zeros(2)   # true current wheel rates [rad/s]
        self._slip = np.zeros((0, 2))  # pre-drawn slip factors (drawn in blocks: one draw per step is slow)
        self._slip_next = 0

    def update(self, forward_speed, yaw_rate, dt):
        """Advance the wheels by dt [s] at rear axle forward speed [m/s] and yaw rate [rad/s]."""
        d = yaw_rate * self.half_track
        left = (forward_speed - d) / self.radius
        right = (forward_speed + d) / self.radius
        self.rate[0], self.rate[1] = left, right
        if self.slip_std > 0:
            if self._slip_next >= len(self._slip):
                self._slip = 1.0 + self.slip_std * self.rng.standard_normal((1024, 2))
                self._slip_next = 0
            f = self._slip[self._slip_next]
            self._slip_next += 1
            self.angle[0] += left * dt * f[0]
            self.angle[1] += right * dt * f[1]
        else:
            self.angle[0] += left * dt
            self.angle[1] += right * dt

    def read(self):
        """(position (2,) [rad] quantized, velocity (2,) [rad/s] noisy), order `WHEEL_NAMES`."""
        position = np.floor(self.angle / self.quantum) * self.quantum
        velocity = self.rate.copy()
        if self.velocity_noise_std > 0:
            velocity += self.rng.normal(0.0, self.velocity_noise_std, 2)
        return position, velocity


class Imu:
    """A planar IMU at base_link: yaw rate and horizontal specific force, with constant bias and noise.

    The acceleration is the mean over the time since the previous reading, (v(t) - v(t_prev)) / (t - t_prev)
    of base_link's world-frame velocity, expressed in the body frame at time t (so it includes the
    centripetal part). z reads gravity (the car stays level).
    """

    def __init__(self, gyro_noise_std, gyro_bias, accel_noise_std, accel_bias, gravity, rng):
        self.gyro_noise_std = gyro_noise_std
        self.gyro_bias = gyro_bias
        self.accel_noise_std = accel_noise_std
        self.accel_bias = np.asarray(accel_bias, dtype=float).reshape(2)
        self.gravity = gravity
        self.rng = rng
        self.last = None  # (t, vx_world, vy_world)

    def reset(self):
        """Forget the previous velocity (after a teleport)."""
        self.last = None

    def read(self, t, yaw, velocity_world, yaw_rate):
        """(angular_velocity_z [rad/s], linear_acceleration (3,) [m/s^2]) at time t [s].

        yaw [rad], velocity_world (2,) [m/s] base_link velocity in the world frame, yaw_rate [rad/s] true.
        """
        vx, vy = float(velocity_world[0]), float(velocity_world[1])
        ax = ay = 0.0
        if self.last is not None and t > self.last[0]:
            dt = t - self.last[0]
            awx, awy = (vx - self.last[1]) / dt, (vy - self.last[2]) / dt
            c, s = math.cos(yaw), math.sin(yaw)
            ax, ay = c * awx + s * awy, -s * awx + c * awy
        self.last = (t, vx, vy)
        gyro = yaw_rate + self.gyro_bias
        acc = np.array([ax + self.accel_bias[0], ay + self.accel_bias[1], self.gravity])
        if self.gyro_noise_std > 0:
            gyro += self.rng.normal(0.0, self.gyro_noise_std)
        if self.accel_noise_std > 0:
            acc[:2] += self.rng.normal(0.0, self.accel_noise_std, 2)
        return gyro, acc
