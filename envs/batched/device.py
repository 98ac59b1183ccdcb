"""N hybrid devices in one pymunk space: :class:`HybridDevice`'s tick evaluated as numpy over N.

The rotor and hand bodies of all N devices live in one :class:`pymunk.Space`; pymunk drifts
their angles (``space.step``) and :mod:`pymunk.batch` writes the half-kicked velocities and
reads the drifted angles as arrays. Every other law (brake, motor, amplifier, sensors, the
velocity-Verlet kicks) is :meth:`HybridDevice.tick` written over arrays, the float operations in
the scalar code's order, so the states agree with N scalar devices bit for bit: the
transcendental functions (``exp``, ``pow``, ``sin``, ``cos``) go through Python's ``math``
element by element because numpy's vectorised versions differ from libm in the last bit for a
few per cent of arguments. tests/test_batched.py checks the equivalence for every preset and
effect.

Bodies carry no shapes and no pivot joints here: the scalar device's pivots pass through the
centres of mass of bodies at rest in translation, so they apply no impulse, and pymunk's drift
of a body without torque is ``angle + (omega + 0) h`` either way (checked bit for bit by the
equivalence test); leaving them out makes the step about three times cheaper.

The batched device keeps the states the env observes and rewards (angles, velocities, coil and
armature states, sensors, tick-mean torques) and the electrical energy books
(``motor_electrical``, ``motor_copper``, ``brake_copper``); it does not keep the scalar device's
mechanical work books (``work_*``, ``brake_peak_friction``).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as pb

from ..device.brake import eddy_coefficients
from ..device.device import HybridDevice
from ..errors import ConfigError
from ..presets import DevicePreset

_ANGLE = pb.BodyFields.ANGLE
_W = pb.BodyFields.ANGULAR_VELOCITY
_ANGLE_W = _ANGLE | _W
NOISE_BLOCK = 128  # standard-normal draws buffered per device (chunking does not change them)
# ``mask.any()`` costs about 2 us on a small array; ``count_nonzero`` answers the same question
# (as an int) in a sixth of that. The engine's per-step cost at a few dozen devices is such
# fixed costs of numpy calls, so the hot paths test masks with it.
_count = np.count_nonzero




def _c(v: float) -> np.ndarray:
    """``v`` as a 0-d float64 array. numpy's ufuncs take a 0-d array operand faster than a
    Python float (no scalar conversion per call; a third less time on a small array), with the
    same value and so the same result: the hot paths keep their constants so."""
    return np.array(float(v))


_ZERO, _ONE, _MINUS_ONE = _c(0.0), _c(1.0), _c(-1.0)


def _which(mask: np.ndarray):
    """The positions where ``mask`` holds, as an index: ``slice(None)`` when it holds
    everywhere (a view instead of a gather), else its indices (empty: none)."""
    return slice(None) if _count(mask) == mask.size else mask.nonzero()[0]


def exact(fn, x: np.ndarray, fallback=None) -> np.ndarray:
    """``fn`` (a ``math`` function) element by element: libm's result, bit for bit. Where
    ``math`` refuses an argument (inf for ``sin``, overflow), the numpy ``fallback`` answers
    (only envs whose state has left the valid range, waiting for their reset, get there)."""
    try:
        return np.fromiter(map(fn, x.tolist()), dtype=np.float64, count=x.size)
    except (ValueError, OverflowError):
        with np.errstate(all="ignore"):
            return (fallback or getattr(np, fn.__name__))(x)


def exact_pow(x: np.ndarray, y: float) -> np.ndarray:
    """``x ** y`` element by element with Python's float power (libm ``pow``)."""
    try:
        return np.fromiter((v ** y for v in x.tolist()), dtype=np.float64, count=x.size)
    except (ValueError, OverflowError, ZeroDivisionError, TypeError):
        with np.errstate(all="ignore"):
            return np.power(x, y)


class BatchedNoise:
    """Per-device standard-normal streams (one :class:`numpy.random.Generator` each), buffered
    ``NOISE_BLOCK`` at a time: the same values as :class:`~..device.sensors.Noise` draws from
    the same generator (a generator's standard normals do not depend on how they are chunked)."""

    def __init__(self, n: int):
        self.rngs: list[np.random.Generator | None] = [None] * n
        self.buf = np.zeros((n, NOISE_BLOCK))
        self.idx = np.full(n, NOISE_BLOCK, dtype=np.intp)
        self._rows = np.arange(n)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        self.rngs[i] = rng
        self.idx[i] = NOISE_BLOCK

    def __call__(self) -> np.ndarray:
        """The next draw of every device [N]."""
        idx = self.idx
        empty = idx >= NOISE_BLOCK
        if _count(empty):
            for r in empty.nonzero()[0].tolist():
                self.buf[r] = self.rngs[r].standard_normal(NOISE_BLOCK)
                idx[r] = 0
        v = self.buf[self._rows, idx]
        idx += 1
        return v


class DelayRing:
    """:class:`~..device.sensors.DelayLine` over arrays: a delay of ``ticks`` pushes for each
    of ``n`` devices, one ring shared by all (every device pushes once per tick; a reset fills a
    device's column with its start value, so the ring's position does not matter)."""

    def __init__(self, ticks: int, n: int):
        self.ticks = ticks
        self.q = np.zeros((ticks, n)) if ticks else None
        self.pos = 0

    def reset(self, idx: np.ndarray, x) -> None:
        if self.q is not None:
            self.q[:, idx] = x

    def push(self, x: np.ndarray) -> np.ndarray:
        q = self.q
        if q is None:
            return x
        out = q[self.pos].copy()
        q[self.pos] = x
        self.pos = (self.pos + 1) % self.ticks
        return out


class PiLoop:
    """The constants of :func:`~..device.amplifier.pi_current_step` for one loop, computed
    once as that function computes them per call (the same floats): ``a = L/h`` [ohm],
    ``kp`` [V/A], ``kdt = ki h`` [V/A], ``kp + kdt``, the denominators ``a + R + kp + kdt``
    and ``a + R`` [ohm], and the voltage limit ``vmax`` [V]."""

    def __init__(self, h: float, L: float, R: float, kp: float, ki: float, vmax: float):
        kdt = ki * h
        a = L / h
        self.a, self.kp, self.kdt, self.kp_kdt = _c(a), _c(kp), _c(kdt), _c(kp + kdt)
        self.den, self.a_R, self.vmax = _c(a + R + kp + kdt), _c(a + R), _c(vmax)
        self.minus_vmax = _c(-vmax)


class BatchedDevice:
    """``n`` devices of one preset. Per-device hand parameters come with :meth:`reset`;
    :meth:`tick` takes arrays [n] (or scalars) of the commands and the hand intent."""

    def __init__(self, preset: DevicePreset, n: int):
        if n < 1:
            raise ValueError(f"BatchedDevice: n must be >= 1, got {n}")
        self.preset, self.n = preset, n
        ref = HybridDevice(preset)  # the scalar device: its constants, computed once by its code
        self.dt, self.substeps, self.h = ref.dt, ref.substeps, ref.h
        h = self.h
        self.J = ref._J
        self.damping = ref._damping
        self.mode = ref._brake_mode
        self.delay = preset.computational_delay
        br, mo, se = ref.brake, ref.motor, ref.sensors
        if br.has_pscale:
            raise ConfigError("presliding_scaling: the batched engine's Dahl brake has a "
                              "constant presliding stiffness; run this preset on the single "
                              "env (vectorization_mode='sync')")
        self.bp, self.mp, self.sp = br.p, mo.p, se.p
        self.brake_ref = br
        self.linear_brake = br._linear
        self.delay_ticks = br.delay_ticks
        bp = br.p
        self.has_lag, self.has_mag, self.has_dahl = br.has_lag, br.has_mag, br.has_dahl
        self.has_sat, self.has_backlash, self.has_eddy = br.has_sat, br.has_backlash, br.has_eddy
        self.drag = br.drag
        self.a1, self.a2, self.a3 = br.a1, br.a2, br.a3
        self.has_coilsat, self.sat_k, self.sat_tanh_k = br.has_coilsat, br.sat_k, br.sat_tanh_k
        tc = bp.coil_time_constant
        self.lag_k = 1.0 - math.exp(-h / tc) if tc > 0 else 1.0
        if self.has_eddy:
            self.eddy_g, self.eddy_c = eddy_coefficients(
                bp.eddy_time_constant, tc if bp.coil_model == "first_order" else 0.0, h)
        self.motor_gain, self.has_cogging = mo.gain, mo.has_cogging
        mp = mo.p
        self.motor_loop = PiLoop(h, mp.inductance, mp.resistance, mp.current_kp, mp.current_ki,
                                 mp.max_voltage) if mp.drive == "current" else None
        self.coil_loop = PiLoop(h, bp.coil_inductance, bp.coil_resistance, bp.amp_kp, bp.amp_ki,
                                bp.amp_max_voltage) if bp.coil_model == "pi_loop" else None
        # Brake.update_electrical's hysteresis term lam * 4 * width * rated torque: 4 * width
        # is exact (a power of two), so lam * (4 width) is lam * 4 * width bit for bit
        self.mag_4w = 4.0 * bp.magnetic_hysteresis_width
        # the hot constants as 0-d arrays (_c): brake, motor, Dahl, half kicks
        self.c_rated_i, self.c_rated_t = _c(bp.rated_current), _c(bp.rated_torque)
        self.c_a1, self.c_a2, self.c_a3 = _c(self.a1), _c(self.a2), _c(self.a3)
        self.c_a3_3, self.c_a2_2 = _c(3 * self.a3), _c(2 * self.a2)  # 3 a3 x is (3 a3) x
        self.c_mag_4w, self.c_mag_w = _c(self.mag_4w), _c(bp.magnetic_hysteresis_current_width)
        self.c_drag, self.c_lag_k = _c(self.drag), _c(self.lag_k)
        self.c_dahl_k = _c(bp.dahl_stiffness)
        self.c_ke, self.c_ratio = _c(mp.back_emf_constant), _c(mp.ratio)
        self.c_imax, self.c_gain = _c(mp.max_current), _c(mo.gain)
        hh = 0.5 * h
        self.c_kr, self.c_J_hh, self.c_nb = _c(hh / self.J), _c(self.J / hh), _c(-self.damping)
        self.quantum, self.torque_alpha = se.quantum, se.torque_alpha
        self.torque_zoh, self.offset, self.vel_alpha = se.torque_zoh, se.offset, se.vel_alpha
        # the sensor placements (Sensors): encoder play and latency, torque-channel latency,
        # the external-torque transducer's offset
        self.user_offset, self.enc_band = se.user_offset, se.enc_band
        self.enc_delay = DelayRing(se.enc_delay.ticks, n)
        self.torque_delay = DelayRing(se.torque_delay.ticks, n)
        self.user_delay = DelayRing(se.user_delay.ticks, n)
        self.encoder_shaft = np.zeros(n)
        self.R_h = ref._R * h
        self.rc_h = ref._rc * h
        # the space: rotors 0..n-1, then hands 0..n-1 (pymunk iterates bodies in insertion order)
        space = pymunk.Space()
        space.iterations = 1
        self.bodies = [pymunk.Body(1.0, self.J) for _ in range(n)] + \
            [pymunk.Body(1.0, preset.hand.inertia) for _ in range(n)]
        space.add(*self.bodies)
        self.space = space
        ids = pb.Buffer()
        pb.get_space_bodies(space, pb.BodyFields.BODY_ID, ids)
        if list(memoryview(ids.int_buf()).cast("P")) != [b.id for b in self.bodies]:
            raise RuntimeError("BatchedDevice: pymunk does not iterate bodies in insertion order")
        self._vel = np.zeros(2 * n)
        self._vel_buf = pb.Buffer()
        self._vel_buf.set_float_buf(self._vel)
        self._ang_buf = pb.Buffer()  # (pymunk's own array: a get would reallocate a set one)
        self._state = np.zeros((2 * n, 2))  # [angle, angular velocity] records (reset)
        self._state_buf = pb.Buffer()
        self._state_buf.set_float_buf(self._state.reshape(-1))
        z = np.zeros
        # per-device state [n]
        self.w, self.wh = z(n), z(n)
        self.th, self.thh = z(n), z(n)
        self.k_grip, self.b_grip, self.kh = z(n), z(n), z(n)
        self.t = z(n)
        self.pending_b, self.pending_m = z(n), z(n)
        self.current_cmd, self.current, self.flux_current = z(n), z(n), z(n)
        self.b_integrator, self.b_voltage = z(n), z(n)
        self.lam, self.x_prev = np.ones(n), z(n)
        self.tau_c, self.capacity = z(n), np.full(n, self.drag)
        self.friction, self.theta_b = z(n), z(n)
        self.stuck = np.zeros(n, dtype=bool)
        self.queue = z((self.delay_ticks, n)) if self.delay_ticks else None
        self.qpos = 0
        self.motor_cmd, self.m_current, self.m_voltage, self.m_integrator = z(n), z(n), z(n), z(n)
        self.s_theta, self.s_velocity = z(n), z(n)
        self.torque_state, self.torque_rate = z(n), z(n)
        self.brake_torque, self.user_torque = np.full(n, self.offset), z(n)
        self.tau_brake, self.tau_motor, self.tau_grip = z(n), z(n), z(n)
        self.motor_copper, self.brake_copper, self.motor_electrical = z(n), z(n), z(n)
        self.noise = BatchedNoise(n)
        self._bt_noise = se.p.torque_sensor != "none" and se.p.torque_sensor_noise > 0
        self._ut_noise = se.p.user_torque_sensor and se.p.user_torque_noise > 0

    # ------------------------------------------------------------------ state
    def quantize(self, theta):
        q = self.quantum
        return np.floor(theta / q + 0.5) * q if q > 0 else theta

    def reset(self, idx: np.ndarray, theta: np.ndarray, hand_inertia: np.ndarray,
              k_grip: np.ndarray, b_grip: np.ndarray, noise_rngs) -> None:
        """Start devices ``idx`` at rest at angles ``theta`` [rad] with the given hands (inertia
        [kg·m²], grip stiffness [N·m/rad] and damping [N·m·s/rad]) and noise generators
        (:meth:`HybridDevice.reset`)."""
        idx = np.asarray(idx, dtype=np.intp)
        theta = np.asarray(theta, dtype=np.float64)
        n = self.n
        buf = pb.Buffer()
        pb.get_space_bodies(self.space, _ANGLE_W, buf)
        st = self._state.reshape(-1)
        st[:] = np.frombuffer(buf.float_buf(), dtype=np.float64)
        s = self._state
        s[idx, 0] = s[idx + n, 0] = theta
        s[idx, 1] = s[idx + n, 1] = 0.0
        pb.set_space_bodies(self.space, _ANGLE_W, self._state_buf)
        for i, J in zip((idx + n).tolist(), np.asarray(hand_inertia).tolist()):
            if self.bodies[i].moment != J:
                self.bodies[i].moment = J
        self.th[idx] = self.thh[idx] = theta
        self.w[idx] = self.wh[idx] = 0.0
        self.k_grip[idx], self.b_grip[idx] = k_grip, b_grip
        self.kh[idx] = (0.5 * self.h) / np.asarray(hand_inertia, dtype=np.float64)
        for a in (self.t, self.pending_b, self.pending_m, self.motor_cmd, self.m_current,
                  self.m_voltage, self.m_integrator, self.s_velocity, self.torque_state,
                  self.torque_rate, self.user_torque, self.tau_brake, self.tau_motor,
                  self.tau_grip, self.motor_copper, self.brake_copper, self.motor_electrical):
            a[idx] = 0.0
        self.reset_brake(idx, theta)
        self.encoder_shaft[idx] = theta
        self.enc_delay.reset(idx, theta)
        self.torque_delay.reset(idx, 0.0)
        self.user_delay.reset(idx, 0.0)
        self.s_theta[idx] = self.quantize(theta)
        self.brake_torque[idx] = self.offset
        for i, rng in zip(idx.tolist(), noise_rngs):
            self.noise.reset(i, rng)

    def reset_brake(self, idx: np.ndarray, theta) -> None:
        """:meth:`Brake.reset` then :meth:`Brake.set_angle` for devices ``idx``."""
        for a in (self.current_cmd, self.current, self.flux_current, self.b_integrator,
                  self.b_voltage, self.x_prev, self.tau_c, self.friction):
            a[idx] = 0.0
        self.lam[idx] = 1.0
        self.capacity[idx] = self.drag
        self.stuck[idx] = False
        self.theta_b[idx] = theta
        if self.queue is not None:
            self.queue[:, idx] = 0.0

    # ------------------------------------------------------------------ laws
    @staticmethod
    def _pi_step(c: PiLoop, i, integ, i_ref, emf):
        """:func:`~..device.amplifier.pi_current_step` over arrays (``emf`` None: zero)."""
        num = c.a * i + c.kp_kdt * i_ref + integ
        if emf is not None:
            num = num - emf
        i_new = num / c.den
        e = i_ref - i_new
        integ_new = integ + c.kdt * e
        v = c.kp * e + integ_new
        vmax = c.vmax
        sat = np.abs(v) > vmax  # v > vmax or v < -vmax (False for NaN, as there)
        if _count(sat):
            v = np.where(sat, np.where(v > _ZERO, vmax, c.minus_vmax), v)
            num = c.a * i + v
            if emf is not None:
                num = num - emf
            i_new = np.where(sat, num / c.a_R, i_new)
            integ_new = np.where(sat, integ, integ_new)
        return i_new, integ_new, v

    def _motor_torque(self, w, th):
        """:meth:`DCMotor.torque` over arrays [N·m]."""
        p = self.mp
        h = self.h
        L, R = p.inductance, p.resistance
        emf = self.c_ke * w * self.c_ratio
        vmax, imax = p.max_voltage, p.max_current
        if self.motor_loop is not None:
            # the held command's current reference (tick)
            i_new, self.m_integrator, v = self._pi_step(
                self.motor_loop, self.m_current, self.m_integrator, self._i_ref, emf)
        else:
            v = np.clip(self.motor_cmd, -vmax, vmax)
            a = L / h
            i_new = (a * self.m_current + v - emf) / (a + R)
        inside = np.abs(i_new) <= self.c_imax  # -imax <= i_new <= imax (False for NaN)
        if _count(inside) != self.n:
            out = ~inside
            a = L / h
            i_lim = np.where(i_new > 0.0, imax, -imax)
            v = np.where(out, (a + R) * i_lim - a * self.m_current + emf, v)
            i_new = np.where(out, i_lim, i_new)
        self.m_current = i_new
        self.m_voltage = v
        tau = self.c_gain * i_new
        if self.has_cogging:
            tau = tau + p.cogging_torque * exact(math.sin, p.cogging_periods * th)
        return tau

    def _update_electrical(self):
        """:meth:`Brake.update_electrical` over arrays, for one substep."""
        p = self.bp
        i_cmd = self.current_cmd
        i0 = self.current
        if not self.has_lag:
            self.current = i_cmd.copy()
        elif p.coil_model == "first_order":
            self.current = self.current + (i_cmd - self.current) * self.c_lag_k
        else:
            self.current, self.b_integrator, self.b_voltage = self._pi_step(
                self.coil_loop, self.current, self.b_integrator, i_cmd, None)
        if self.has_eddy:
            f0 = self.flux_current
            if self.eddy_c:
                self.flux_current = (i_cmd + (f0 - i_cmd) * self.eddy_g
                                     + (i0 - i_cmd) * self.eddy_c)
            else:
                self.flux_current = self.current + (f0 - self.current) * self.eddy_g
            x = self.flux_current / self.c_rated_i
        else:
            x = self.current / self.c_rated_i
        x = np.where(x < _ZERO, _ZERO, x)
        if self.has_coilsat:  # Brake.saturate
            x = exact(math.tanh, self.sat_k * x) / self.sat_tanh_k
        if self.linear_brake:  # (0 x + 0) x + 1 = 1 exactly for the finite coil current
            tau = self.c_rated_t * x
        else:
            tau = self.c_rated_t * ((self.c_a3 * x + self.c_a2) * x + self.c_a1) * x
        if self.has_mag:
            dx = x - self.x_prev
            nz = _which(dx != _ZERO)
            if isinstance(nz, slice) or nz.size:
                d = dx[nz]
                s = np.where(d > _ZERO, _ONE, _MINUS_ONE)
                lam = self.lam
                lam[nz] = s + (lam[nz] - s) * exact(math.exp, -np.abs(d) / self.c_mag_w)
            tau = np.where(x < _ONE, tau - self.lam * self.c_mag_4w * self.c_rated_t * x
                           * (_ONE - x), tau)
        self.x_prev = x
        if self.has_sat:  # tau > rated ? rated : tau (rated > 0: min gives it, NaN kept)
            tau = np.minimum(tau, self.c_rated_t)
        self.tau_c = np.where(tau > _ZERO, tau, _ZERO)
        self.capacity = self.tau_c + self.c_drag

    @staticmethod
    def _clip(f, cap, dead=None):
        """Brake's friction clip over arrays: ``f`` within ``[-cap, cap]``, 0 where ``cap <= 0``
        (``dead``, computed when not given). Where every capacity is positive (the usual case:
        cap = tau_c + drag, tau_c >= 0 and never NaN), min/max give that chain of np.where's
        result bit for bit (NaN and signed zeros included) in fewer calls."""
        if dead is None:
            dead = cap <= 0.0
        if _count(dead):
            return np.where(dead, 0.0, np.where(f > cap, cap, np.where(f < -cap, -cap, f)))
        return np.minimum(np.maximum(f, -cap), cap)

    def _dahl(self, dtheta):
        """:meth:`Brake._dahl` over arrays."""
        cap = self.capacity
        f = self.friction
        dead = cap <= _ZERO
        moved = dtheta != _ZERO
        if _count(dead):
            moved &= ~dead
        m = _which(moved)
        if isinstance(m, slice) or m.size:
            dt_, c = dtheta[m], cap[m]
            s = np.where(dt_ > _ZERO, _ONE, _MINUS_ONE)
            # w0 < 0 ? 0 : w0; 1 - q is never -0, so max gives it (NaN kept)
            w0 = np.maximum(_ONE - f[m] * s / c, _ZERO)
            d = self.c_dahl_k * np.abs(dt_) / c
            a = self.bp.dahl_alpha
            if a == 1.0:
                w = w0 * exact(math.exp, -d)
            elif a > 1.0:
                w = np.zeros_like(w0)
                pos = w0 > 0
                if _count(pos):
                    w[pos] = exact_pow(exact_pow(w0[pos], 1.0 - a) + (a - 1.0) * d[pos],
                                       1.0 / (1.0 - a))
            else:
                base = exact_pow(w0, 1.0 - a) - (1.0 - a) * d
                w = np.zeros_like(w0)
                pos = base > 0
                if _count(pos):
                    w[pos] = exact_pow(base[pos], 1.0 / (1.0 - a))
            f = f.copy()
            f[m] = s * c * (_ONE - w)
        self.friction = self._clip(f, cap, dead)

    def _play(self, theta):
        """:meth:`Brake._play` over arrays: move the brake rotor, return its displacement."""
        half = 0.5 * self.bp.backlash
        tb0 = self.theta_b
        tb = np.where(theta - tb0 > half, theta - half,
                      np.where(tb0 - theta > half, theta + half, tb0))
        self.theta_b = tb
        return tb - tb0

    def _dahl_play(self, theta):
        """:meth:`Brake._dahl_play` over arrays: a Dahl brake behind the dead band, its strain
        unloading elastically while the shaft is inside the band."""
        bp = self.bp
        half = 0.5 * bp.backlash
        tb = self.theta_b
        gap = theta - tb
        hi, lo = gap > half, gap < -half
        d = np.where(hi, gap - half, np.where(lo, gap + half, 0.0))
        f0 = self.friction
        inside = ~(hi | lo) & (f0 != 0.0)
        if not _count(inside):
            self._dahl(d)
            self.theta_b = tb + d
            return
        cap = self.capacity
        s = np.where(f0 > 0.0, -1.0, 1.0)  # the rotor relaxes against its friction's sign
        dr = gap + s * half  # the rotor's displacement to the shaft's edge
        ds = dr * s
        relax = inside & (cap > 0.0) & (ds > 0.0)
        dead = inside & ~(cap > 0.0)  # no capacity: no strain
        # (inside, cap > 0, ds == 0: the shaft rests on the edge, _dahl(0) clips to capacity)
        free = np.zeros(self.n)
        r = relax.nonzero()[0]
        if r.size:  # Brake._dahl_unload_length
            c = cap[r]
            w0 = 1.0 + np.minimum(np.abs(f0[r]), c) / c
            a = bp.dahl_alpha
            if a == 1.0:
                D = exact(math.log, w0)
            else:
                D = (exact_pow(w0, 1.0 - a) - 1.0) / (1.0 - a)
            free[r] = D * c / bp.dahl_stiffness
        release = relax & (ds >= free)  # the strain is released before the rotor meets the edge
        d = np.where(relax & ~release, dr, d)
        self._dahl(d)
        self.friction = np.where(release | dead, 0.0, self.friction)
        self.theta_b = np.where(release, tb + s * free, tb + d)

    def _rotor_torque(self, theta, omega, tau_other, reach_time):
        """:meth:`Brake.rotor_torque` over arrays (kick of h/2, inertia J); sets ``stuck``."""
        J, dt = self.J, 0.5 * self.h
        if self.has_dahl:
            self.stuck = np.zeros(self.n, dtype=bool)
            if self.has_backlash:
                self._dahl_play(theta)
            else:
                self._dahl(theta - self.theta_b)
                self.theta_b = theta
            return -self.friction
        cap = self.capacity
        act = ~(cap <= 0.0)
        if self.has_backlash:
            self._play(theta)
            half = 0.5 * self.bp.backlash
            w_free = omega + tau_other * dt / J
            reach = theta - self.theta_b + w_free * reach_time
            act &= ((reach >= half - 1e-12) & (w_free > 0)) | \
                ((reach <= -half + 1e-12) & (w_free < 0))
        tau_stop = -(tau_other + omega * (J / dt))
        stuck = act & (-cap <= tau_stop) & (tau_stop <= cap)
        w_free = omega + tau_other * (dt / J)
        tau = np.where(stuck, tau_stop, np.where(w_free > 0, -cap, cap))
        self.friction = np.where(act, -tau, 0.0)
        tau = np.where(act, tau, 0.0)
        self.stuck = stuck
        return tau

    def command_brake(self, torque):
        """:meth:`Brake.command` over arrays [N·m]: the coil current command (after the
        transport delay)."""
        y = torque / self.c_rated_t
        # y < 0 ? 0 : (y > 1 ? 1 : y): max/min give it but for y = -0 (+0 then); a zero y
        # commands zero current either way
        y = np.minimum(np.maximum(y, _ZERO), _ONE)
        if self.linear_brake:
            i_cmd = np.where(y != _ZERO, y * self.c_rated_i, _ZERO)
        else:
            a1, a2, a3 = self.c_a1, self.c_a2, self.c_a3
            a3_3, a2_2 = self.c_a3_3, self.c_a2_2
            x = y
            for _ in range(6):  # Newton as Brake.current_for_torque (f == 0 keeps x exactly)
                f = ((a3 * x + a2) * x + a1) * x - y
                x = x - f / ((a3_3 * x + a2_2) * x + a1)
                x = np.minimum(np.maximum(x, _ZERO), _ONE)
            if self.has_coilsat:  # Brake.unsaturate, the flux fraction back to the current
                u = exact(math.atanh, x * self.sat_tanh_k) / self.sat_k
                x = np.minimum(np.where(x > 0.0, u, 0.0), 1.0)
            i_cmd = np.where(y == _ZERO, _ZERO, x * self.c_rated_i)
        if self.queue is not None:  # transport delay: a ring of delay_ticks commands
            q = self.queue
            out = q[self.qpos].copy()
            q[self.qpos] = i_cmd
            self.qpos = (self.qpos + 1) % self.delay_ticks
            i_cmd = out
        self.current_cmd = i_cmd

    # ------------------------------------------------------------------ tick
    def tick(self, brake_cmd, motor_cmd, hand_force=0.0, hand_ref=0.0, hand_ref_vel=0.0,
             hand_k=0.0, hand_b=0.0, external=0.0) -> None:
        """One control tick of every device (:meth:`HybridDevice.tick` over arrays [n])."""
        brake_cmd = np.asarray(brake_cmd, dtype=np.float64)
        motor_cmd = np.asarray(motor_cmd, dtype=np.float64)
        if self.delay:
            (brake_cmd, self.pending_b) = (self.pending_b, brake_cmd)
            (motor_cmd, self.pending_m) = (self.pending_m, motor_cmd)
        self.command_brake(brake_cmd)
        self.motor_cmd = motor_cmd
        if self.motor_loop is not None:  # DCMotor.torque's i_ref, the same every substep
            imax = self.c_imax  # > 0: min/max give the scalar clip bit for bit
            self._i_ref = np.minimum(np.maximum(motor_cmd / self.c_gain, -imax), imax)
        n = self.n
        h = self.h
        kr, J_hh, nb = self.c_kr, self.c_J_hh, self.c_nb  # h/2 / J, J / (h/2), -damping
        kh = self.kh
        mode = self.mode
        kg, bg = self.k_grip, self.b_grip
        sp, vel, vbuf, abuf = self.space, self._vel, self._vel_buf, self._ang_buf
        w1_out, wh_out = vel[:n], vel[n:]
        sb = sm = ss = sgd = e_el = e_cu = e_bc = 0.0
        th, w, thh, wh = self.th, self.w, self.thh, self.wh
        stuck = self.stuck
        tau_b = None
        hk_ref = hand_k * hand_ref  # the hand servo's reference term, the same every substep
        for _ in range(self.substeps):
            tau_m = self._motor_torque(w, th)
            self._update_electrical()
            cap = self.capacity
            tau_d = nb * w
            g_damp = bg * (wh - w)
            held = tau_m + g_damp + external + tau_d
            hand_held = hand_force + hand_b * (hand_ref_vel - wh) - g_damp + hk_ref
            spring = kg * (thh - th)
            tau_other = held + spring
            # first half kick (torques at the substep's start), into the velocity buffer
            if mode == 0:
                tau_b, stuck = self._karnopp(w, tau_other, cap, kr, J_hh)
            elif mode == 1:
                f = self.friction = self._clip(self.friction, cap)
                tau_b = -f
            else:
                tau_b = self._rotor_torque(th, w, tau_other, 0.0)
                stuck = self.stuck
            # w1 and wh are views of the velocity buffer, read by pymunk and this substep only
            w1 = np.add(w, kr * (tau_other + tau_b), out=w1_out)
            if mode != 1:
                w1[stuck] = 0.0
            sb = sb + tau_b
            ss = ss + spring
            wh = np.add(wh, kh * (hand_held - hand_k * thh - spring), out=wh_out)
            # drift (pymunk), then the second half kick at the new angles
            pb.set_space_bodies(sp, _W, vbuf)
            sp.step(h)
            abuf.clear()
            pb.get_space_bodies(sp, _ANGLE, abuf)
            ang = np.frombuffer(abuf.float_buf(), dtype=np.float64)
            th, thh = ang[:n].copy(), ang[n:].copy()
            spring = kg * (thh - th)
            tau_other = held + spring
            if mode == 0:
                tau_b, stuck = self._karnopp(w1, tau_other, cap, kr, J_hh)
            elif mode == 1:
                self._dahl(th - self.theta_b)
                self.theta_b = th
                tau_b = -self.friction
            else:
                tau_b = self._rotor_torque(th, w1, tau_other, 0.0)
                stuck = self.stuck
            w = w1 + kr * (tau_other + tau_b)
            if mode != 1:
                w[stuck] = 0.0
            sb = sb + tau_b
            ss = ss + spring
            wh = wh + kh * (hand_held - hand_k * thh - spring)
            sm = sm + tau_m
            sgd = sgd + g_damp
            i = self.m_current
            e_el = e_el + self.m_voltage * i
            e_cu = e_cu + i * i
            ic = self.current
            e_bc = e_bc + ic * ic
        self.th, self.w, self.thh, self.wh = th, w, thh, wh
        if mode == 0:
            self.friction, self.stuck = -tau_b, stuck
        ns = self.substeps
        self.tau_brake = sb / (2 * ns)
        self.tau_grip = ss / (2 * ns) + sgd / ns
        self.tau_motor = sm / ns
        self.motor_electrical = self.motor_electrical + e_el * self.h
        self.motor_copper = self.motor_copper + e_cu * self.R_h
        self.brake_copper = self.brake_copper + e_bc * self.rc_h
        self.t = self.t + self.dt
        self._measure(th, self.tau_brake, self.tau_grip)

    @staticmethod
    def _karnopp(w, tau_other, cap, kr, J_hh):
        """One half kick's Karnopp brake (no backlash, no Dahl): the torque that stops the
        rotor where the capacity suffices (stuck), else the capacity against the free motion.
        Returns (brake torque [N·m], stuck)."""
        tau_b = -(tau_other + w * J_hh)
        stuck = np.abs(tau_b) <= cap  # -cap <= tau_b <= cap (cap >= 0; False for NaN)
        tau_b = np.where(stuck, tau_b, np.where(w + tau_other * kr > _ZERO, -cap, cap))
        return tau_b, stuck

    def _measure(self, theta, brake_torque, grip_torque):
        """:meth:`Sensors.measure` over arrays."""
        if self.enc_band > 0.0:  # sensors.play over arrays
            half = 0.5 * self.enc_band
            f = self.encoder_shaft
            theta = self.encoder_shaft = np.where(theta - f > half, theta - half,
                                                  np.where(f - theta > half, theta + half, f))
        th = self.quantize(self.enc_delay.push(theta))
        v_raw = (th - self.s_theta) / self.dt
        self.s_velocity = self.s_velocity + self.vel_alpha * (v_raw - self.s_velocity)
        self.s_theta = th
        p = self.sp
        if p.torque_sensor != "none":
            if self.torque_zoh is None:
                self.torque_state = self.torque_state + self.torque_alpha * (
                    brake_torque - self.torque_state)
            else:
                a11, a12, a21, a22 = self.torque_zoh
                e, v = self.torque_state - brake_torque, self.torque_rate
                self.torque_state = brake_torque + a11 * e + a12 * v
                self.torque_rate = a21 * e + a22 * v
            nz = p.torque_sensor_noise * self.noise() if self._bt_noise else 0.0
            self.brake_torque = self.torque_delay.push(self.torque_state) + self.offset + nz
        if p.user_torque_sensor:
            nz = p.user_torque_noise * self.noise() if self._ut_noise else 0.0
            self.user_torque = self.user_delay.push(grip_torque) + self.user_offset + nz
