"""Rate gyro and accelerometer with the usual stochastic error model (IEEE Std 952; Basilisk's
imuSensor).

Gyro, per axis, read every Δt = 1 / rate_hz:

    ω̃ = ω + b + n,  n ~ N(0, N² / Δt)           angle random walk N (rad/s/√Hz)
    b = b0 + b_rw + b_gm
    b_rw(t + Δ) = b_rw(t) + K √Δ η                rate random walk K (rad/s²/√Hz)
    b_gm(t + Δ) = e^(−Δ/T) b_gm(t) + B √(1 − e^(−2Δ/T)) η    bias instability B (rad/s)

b_gm is a first-order Gauss-Markov process of stationary σ = B and correlation time
T = BIAS_CORRELATION_S, the common model of bias instability when only B is given; b_rw and
b_gm start at 0. Δ is the
time since the previous reading, so the processes are exact whatever the reading times.
The white-noise σ is N √rate_hz at the nominal rate: a sensor that integrates over Δt.

Accelerometer: the specific force at the IMU's position (what a proof mass feels: every force
but gravity), ã = f + n_a, n_a ~ N(0, A² / Δt), A the velocity random walk (m/s²/√Hz).
"""
import math


BIAS_CORRELATION_S = 100.0
BLOCK = 256  # readings' normals drawn at once (a draw per reading costs more than the rest)


class Imu:
    """One IMU (scenario.Imu spec) drawing from its own numpy Generator."""

    def __init__(self, spec, rng):
        self.spec = spec
        self.rng = rng
        self.gyro_sigma = spec.gyro_noise_density * math.sqrt(spec.rate_hz)
        self.accel_sigma = spec.accel_noise_density * math.sqrt(spec.rate_hz)
        self.reset()

    def reset(self):
        self.walk = (0.0, 0.0, 0.0)
        self.markov = (0.0, 0.0, 0.0)
        self.last_t = None
        self._normals = iter(())

    @property
    def bias(self):
        """The gyro bias now (rad/s, stack axes)."""
        return tuple(b + w + m for b, w, m in zip(self.spec.initial_bias, self.walk, self.markov))

    def covariances(self):
        """(gyro, accelerometer) variances per axis for the message: white noise plus the
        stationary bias-instability variance (rad²/s², m²/s⁴)."""
        return (self.gyro_sigma ** 2 + self.spec.gyro_bias_instability ** 2,
                self.accel_sigma ** 2)

    def read(self, t, omega, specific_force):
        """(ω̃, ã) 3-tuples for the true rate (rad/s) and specific force (m/s²) in stack axes
        at sim time t. Twelve standard normals per reading, in a fixed order, taken from
        blocks of BLOCK readings drawn at once."""
        draws = next(self._normals, None)
        if draws is None:
            self._normals = iter(self.rng.standard_normal((BLOCK, 12)).tolist())
            draws = next(self._normals)
        if self.last_t is not None:
            self._propagate(t - self.last_t, draws[3:6], draws[6:9])
        self.last_t = t
        g, a = self.gyro_sigma, self.accel_sigma
        gyro = tuple(w + b + g * n for w, b, n in zip(omega, self.bias, draws[0:3]))
        accel = tuple(f + a * n for f, n in zip(specific_force, draws[9:12]))
        return gyro, accel

    def _propagate(self, dt, walk_draw, markov_draw):
        s = self.spec
        k = s.gyro_random_walk * math.sqrt(dt)
        self.walk = tuple(w + k * n for w, n in zip(self.walk, walk_draw))
        keep = math.exp(-dt / BIAS_CORRELATION_S)
        spread = s.gyro_bias_instability * math.sqrt(1.0 - keep * keep)
        self.markov = tuple(keep * m + spread * n for m, n in zip(self.markov, markov_draw))
