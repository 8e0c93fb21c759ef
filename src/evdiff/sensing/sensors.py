"""Sensor models: each sensed row of the measurement vector goes through its own delay
line, sample-and-hold, bias, Gaussian noise and quantiser (docs/sensing.md section 1).

Typical use::

    from evdiff.sensing.sensors import load_sensors, pack, initial_state, sense
    sp = pack(load_sensors("automotive"), ts=1e-3)
    ss = initial_state(sp)
    sense(sp, ss, meas)      # every controller sample, in place on the measurement vector

The noise comes from the kernel's own generator (xorshift64*, Box-Muller), whose state is
in ``ss``: the same seed gives the same run bit for bit, and nothing else draws from it.
The 64-bit generator state is kept as two 32-bit halves (exact in float64) and all its
integer arithmetic stays below 2^63, so the compiled kernel and its Python execution
(``NUMBA_DISABLE_JIT=1``) give the same numbers.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np
from pydantic import Field, ValidationError, create_model, field_validator

from evdiff._jit import njit
from evdiff._plausible import CheckedModel, plausible
from evdiff._yamlfile import problem, read_yaml
from evdiff.errors import EvdiffInputError, quote
from evdiff.layout import Layout, Row, Table
from evdiff.models.layout import M_AX, M_AY, M_DELTA, M_R, M_SOG, M_TQ, M_W1, MOTORS, N_MEAS

PRESETS = Path(__file__).parent / "presets"


class SensorsError(EvdiffInputError):
    """A sensor set that cannot be used: names the file or preset, the channel and the bound."""

MAX_DELAY_SAMPLES = 100
"""Longest delay a channel may have, in controller samples (the ring buffers' length - 1):
100 ms at 1 kHz, already longer than any sensor on a car's bus."""


class SensorChannel(CheckedModel):
    """One sensor: how often it samples, its delay, bias, noise and resolution. Plausible:
    a rate up to 100 kHz (the fastest controller sample, 1e-5 s); the noise, bias and
    resolution have the plausible size of their channel's signal (:data:`SIGNAL_SCALES`)."""

    rate_Hz: float = Field(default=0.0, ge=0, json_schema_extra=plausible(0.0, 1e5),
                           description="sampling rate; 0: every controller sample")
    noise_std: float = Field(default=0.0, ge=0, description="standard deviation of white Gaussian noise, signal's unit")
    bias: float = Field(default=0.0, description="constant offset, signal's unit")
    delay_s: float = Field(default=0.0, ge=0, description="transport delay; a whole multiple of the controller's ts")
    quantum: float = Field(default=0.0, ge=0, description="resolution, signal's unit; 0: none")


SIGNAL_SCALES = {
    # channel: the largest plausible noise std, |bias| and resolution, in the signal's unit,
    # and why: an error as large as the signal a manoeuvre makes is no sensor, and a value
    # 1e3 x the automotive preset's says a unit slip (deg for rad, mg for m/s^2)
    "yaw_rate": 0.5,            # rad/s: the 0.1 rad step's whole yaw rate is ~1 rad/s (preset noise 0.0017)
    "ax": 5.0,                  # m/s^2: half a g (preset 0.02)
    "ay": 5.0,                  # m/s^2: half a g (preset 0.02)
    "wheel_speed": 10.0,        # rad/s: ~15 % of 70 rad/s at 15 m/s (preset 0.1)
    "steer": 0.1,               # rad: the amplitude of the paper's steering tests (preset 0.0002)
    "speed_over_ground": 5.0,   # m/s: a third of the paper's 15 m/s (preset 0.05)
    "motor_torque": 1000.0,     # N m: twice fsae-ev's motor cap (preset 1.0)
}


def _channel_model(channel: str) -> type[SensorChannel]:
    """:class:`SensorChannel` with the plausible sizes of ``channel``'s signal."""
    scale = SIGNAL_SCALES[channel]
    doc = SensorChannel.model_fields
    return create_model(
        f"SensorChannel_{channel}", __base__=SensorChannel, __doc__=SensorChannel.__doc__,
        noise_std=(float, Field(default=0.0, ge=0, json_schema_extra=plausible(0.0, scale),
                                description=doc["noise_std"].description)),
        bias=(float, Field(default=0.0, json_schema_extra=plausible(-scale, scale), description=doc["bias"].description)),
        quantum=(float, Field(default=0.0, ge=0, json_schema_extra=plausible(0.0, scale),
                              description=doc["quantum"].description)))


CHANNELS = tuple(SIGNAL_SCALES)  # the sensor set's channels, in its order
_CH = {name: _channel_model(name) for name in CHANNELS}


class Sensors(CheckedModel):
    """The controller's sensor set. ``speed_over_ground`` None: the car has no GNSS (its
    row then reads NaN, so nothing can use the true value by mistake). Values outside a
    channel's plausible range are refused unless the set says ``allow_implausible: true``
    (read through :func:`load_sensors`, a file or a mapping, which hands the override to the
    channels; ``Sensors(...)`` made directly holds every channel to its range)."""

    yaw_rate: _CH["yaw_rate"] = Field(default_factory=_CH["yaw_rate"], description="gyro, rad/s")
    ax: _CH["ax"] = Field(default_factory=_CH["ax"], description="longitudinal accelerometer, m/s^2")
    ay: _CH["ay"] = Field(default_factory=_CH["ay"], description="lateral accelerometer, m/s^2")
    wheel_speed: _CH["wheel_speed"] = Field(default_factory=_CH["wheel_speed"],
                                            description="each of the four wheel-speed sensors, rad/s")
    steer: _CH["steer"] = Field(default_factory=_CH["steer"], description="road-wheel steer angle, rad")
    speed_over_ground: _CH["speed_over_ground"] | None = Field(default=None, description="GNSS speed, m/s; None: no GNSS")
    motor_torque: _CH["motor_torque"] = Field(default_factory=_CH["motor_torque"],
                                              description="each motor's torque as its inverter reports it, N m")
    seed: int = Field(default=0, ge=0, le=2**53, description="seed of the noise generator (exact in float64)")
    allow_implausible: bool = Field(
        default=False, description="accept values outside the plausible ranges (the physical bounds still hold)")

    @field_validator(*CHANNELS, mode="before")
    @classmethod
    def _channel_as_data(cls, value):
        """A :class:`SensorChannel` made in Python is checked as its channel's (its data again)."""
        return value.model_dump() if isinstance(value, SensorChannel) else value


SENSORS_HINT = "set allow_implausible: true at the top of the sensors file if you mean it"


# the sensed signals, each a row of the measurement vector; the four wheels share a channel
SIGNALS = (("yaw_rate", "yaw_rate", M_R), ("ax", "ax", M_AX), ("ay", "ay", M_AY),
           ("wheel_speed_fl", "wheel_speed", M_W1), ("wheel_speed_fr", "wheel_speed", M_W1 + 1),
           ("wheel_speed_rr", "wheel_speed", M_W1 + 2), ("wheel_speed_rl", "wheel_speed", M_W1 + 3),
           ("steer", "steer", M_DELTA), ("speed_over_ground", "speed_over_ground", M_SOG),
           *((f"motor_torque_{m}", "motor_torque", M_TQ + i) for i, m in enumerate(MOTORS)))
N_SIG = len(SIGNALS)

# --- the packed parameters: a header, then one block per signal ---------------------------------------
CHANNEL = Layout("sensor channel", [
    Row("row", "-", "index of the signal in the measurement vector"),
    Row("present", "flag", "1: sensed; 0: the car has no such sensor (the row reads NaN)"),
    Row("period_samples", "-", "controller samples between two sensor samples; 0: every sample"),
    Row("noise_std", "signal", "standard deviation of the noise"),
    Row("bias", "signal", "constant offset"),
    Row("delay_samples", "-", "delay in controller samples"),
    Row("quantum", "signal", "resolution; 0: none"),
])
C_ROW, C_PRESENT, C_PERIOD, C_NOISE, C_BIAS, C_DELAY, C_QUANTUM = (CHANNEL[r.name] for r in CHANNEL)
N_CH = CHANNEL.size
PARAMS = Layout.join("sensor parameters", [
    ("", Layout("sensors, common", [Row("sample_time_s", "s", "controller sample time ts"),
                                    Row("seed", "-", "seed of the noise generator")])),
    *((name, CHANNEL) for name, _, _ in SIGNALS)])
P_TS, P_SEED = PARAMS["sample_time_s"], PARAMS["seed"]
P_FIRST = PARAMS.offset(SIGNALS[0][0])
assert all(PARAMS.offset(name) == P_FIRST + j * N_CH for j, (name, _, _) in enumerate(SIGNALS))

# --- the state: the generator, the ring head, per signal the held value and countdown; the rings -----
PER_SIGNAL = Layout("sensor signal state", [
    Row("held", "signal", "the value the sensor last output (held between its samples)"),
    Row("countdown", "-", "controller samples to the sensor's next sample (<= 0: sample now)"),
])
K_HELD, K_COUNT = PER_SIGNAL["held"], PER_SIGNAL["countdown"]
N_PS = PER_SIGNAL.size
RING = MAX_DELAY_SAMPLES + 1
STATE = Layout.join("sensor state", [
    ("", Layout("sensors, common state", [
        Row("rng_hi", "-", "generator state, upper 32 bits"),
        Row("rng_lo", "-", "generator state, lower 32 bits"),
        Row("head", "-", "ring index the current true values are written to"),
        Row("first_sample", "flag", "1 until the first sample (the rings are then filled with it)"),
        Row("ring_length", "-", "length of each delay ring (the table's row count)"),
    ])),
    *((name, PER_SIGNAL) for name, _, _ in SIGNALS)])
# the delay rings follow the fixed rows: a table, one column (a ring) per signal
STATE = Layout(STATE.title, STATE.rows, Table("ring_length", tuple(
    Row(f"{name}_ring", "signal", "delay line of the true values") for name, _, _ in SIGNALS)),
    {name: STATE.offset(name) for name, _, _ in SIGNALS})
K_RNG_HI, K_RNG_LO, K_HEAD, K_FIRST = STATE["rng_hi"], STATE["rng_lo"], STATE["head"], STATE["first_sample"]
K_SIG = STATE.offset(SIGNALS[0][0])
K_RINGS = STATE.size
K_RING_N = STATE["ring_length"]
assert all(STATE.offset(name) == K_SIG + j * N_PS for j, (name, _, _) in enumerate(SIGNALS))


def load_sensors(name_or_path: str | Path | Mapping = "ideal") -> Sensors:
    """A shipped preset by name (``"ideal"``, ``"automotive"``), a YAML file by path, or a
    mapping of the same content. A bad value is refused with one error that names the
    channel and the bound."""
    if isinstance(name_or_path, Mapping):
        data, source = dict(name_or_path), "sensors"
    else:
        p = Path(name_or_path)
        if not p.suffix and (PRESETS / f"{p.name}.yaml").exists():
            p = PRESETS / f"{p.name}.yaml"
        if not p.exists():
            names = sorted(q.stem for q in PRESETS.glob("*.yaml"))
            raise SensorsError(f"sensors: no preset or file {quote(str(name_or_path))} (presets: {', '.join(names)})")
        data, source = read_yaml(p, SensorsError)[0] or {}, p.name
        if not isinstance(data, Mapping):
            raise SensorsError(f"{source}: expected a mapping of sensor channels, got {type(data).__name__}")
    allow = data.get("allow_implausible", False)
    if not isinstance(allow, bool):
        raise SensorsError(f"{source}: setting 'allow_implausible': must be true or false (got {quote(allow)})")
    try:
        return Sensors.model_validate(data, context={"allow_implausible": allow, "implausible_hint": SENSORS_HINT})
    except ValidationError as err:
        e = err.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        channel = str(e["loc"][0]) if e["loc"] else "?"
        raise SensorsError(f"{source}: channel '{channel}': setting '{where}': {problem(e)}") from None


def pack(sensors: Sensors, ts: float) -> np.ndarray:
    """The packed parameters of :func:`sense` for the controller sample time ``ts`` (s).
    Refuses a delay that is not a whole number of samples or longer than
    :data:`MAX_DELAY_SAMPLES`, and a rate above 1/ts, naming the channel."""
    if not (math.isfinite(ts) and ts > 0):
        raise SensorsError(f"sensors: the controller sample time ts must be > 0 s, got {ts!r}")
    values = {"sample_time_s": ts, "seed": float(sensors.seed)}
    for name, channel, row in SIGNALS:
        ch = getattr(sensors, channel)
        present = ch is not None
        ch = ch or SensorChannel()
        k = ch.delay_s / ts
        if abs(k - round(k)) > 1e-6 * max(1.0, k):
            raise SensorsError(f"sensors: channel '{channel}': delay_s = {ch.delay_s} s is not a whole multiple "
                             f"of the controller sample time ts = {ts} s")
        if round(k) > MAX_DELAY_SAMPLES:
            raise SensorsError(f"sensors: channel '{channel}': delay_s = {ch.delay_s} s is longer than "
                             f"{MAX_DELAY_SAMPLES} samples of ts = {ts} s")
        if ch.rate_Hz * ts > 1.0 + 1e-9:
            raise SensorsError(f"sensors: channel '{channel}': rate_Hz = {ch.rate_Hz} is above the controller's "
                             f"rate 1/ts = {1 / ts:g} Hz (it could not be seen)")
        vals = {"row": row, "present": 1.0 if present else 0.0,
                "period_samples": 0.0 if ch.rate_Hz == 0 else 1.0 / (ch.rate_Hz * ts),
                "noise_std": ch.noise_std, "bias": ch.bias, "delay_samples": float(round(k)),
                "quantum": ch.quantum}
        values.update({f"{name}.{key}": v for key, v in vals.items()})
    return PARAMS.pack(values)


_M64 = (1 << 64) - 1


def _splitmix64(x: int) -> int:
    """One step of splitmix64 (Vigna): spreads a small seed over 64 bits."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def initial_state(sp: np.ndarray) -> np.ndarray:
    """The sensors' memory at the start: the generator seeded, the rings empty (filled with
    the first sample's values), every sensor due to sample at once."""
    seed = int(sp[P_SEED])
    s = _splitmix64(seed) or 0x9E3779B97F4A7C15  # xorshift must not start from 0
    values = {name: 0.0 for name in STATE.names if name != "ring_length"}
    values.update(rng_hi=float(s >> 32), rng_lo=float(s & 0xFFFFFFFF), first_sample=1.0)
    ss = STATE.pack(values, np.zeros((RING, N_SIG)))
    return ss


_M32 = 0xFFFFFFFF
# xorshift64* multiplier 0x2545F4914F6CDD1D as 16-bit limbs, low first
_C0, _C1, _C2, _C3 = 0xDD1D, 0x4F6C, 0xF491, 0x2545
_CLO, _CHI = (_C1 << 16) | _C0, (_C3 << 16) | _C2


@njit(inline="always")
def _mul32(a, b):
    """(high 32 bits, low 32 bits) of a * b for a, b < 2^32, with no product above 2^34."""
    a0, a1 = a & 0xFFFF, a >> 16
    b0, b1 = b & 0xFFFF, b >> 16
    mid = a1 * b0 + a0 * b1
    low = a0 * b0 + ((mid & 0xFFFF) << 16)
    return (low >> 32) + (mid >> 16) + a1 * b1, low & _M32


@njit(inline="always")
def _mul_lo32(a, b):
    """(a * b) mod 2^32 for a, b < 2^32."""
    return ((a & 0xFFFF) * b + ((((a >> 16) * b) & 0xFFFF) << 16)) & _M32


@njit
def uniform(ss):
    """Next uniform number in (0, 1) of the generator in ``ss`` (xorshift64*, Vigna 2016;
    the top 53 bits of the scrambled output, centred in their cell so that 0 never comes)."""
    hi, lo = int(ss[K_RNG_HI]), int(ss[K_RNG_LO])
    # x ^= x >> 12
    lo ^= ((lo >> 12) | (hi << 20)) & _M32
    hi ^= hi >> 12
    # x ^= x << 25
    hi ^= ((hi << 25) | (lo >> 7)) & _M32
    lo ^= (lo << 25) & _M32
    # x ^= x >> 27
    lo ^= ((lo >> 27) | (hi << 5)) & _M32
    hi ^= hi >> 27
    ss[K_RNG_HI], ss[K_RNG_LO] = float(hi), float(lo)
    # x * 0x2545F4914F6CDD1D mod 2^64
    carry, out_lo = _mul32(lo, _CLO)
    out_hi = (carry + _mul_lo32(hi, _CLO) + _mul_lo32(lo, _CHI)) & _M32
    return ((out_hi << 21) + (out_lo >> 11) + 0.5) / 9007199254740992.0


@njit
def normal(ss):
    """A standard normal number (Box-Muller, the cosine branch)."""
    u1 = uniform(ss)
    u2 = uniform(ss)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit
def sense(sp, ss, meas):
    """One controller sample of every sensor, in place on the measurement vector: the true
    value enters the channel's delay line; when the sensor samples (at its rate) it takes
    the delayed value, adds bias and noise and quantises it; between its samples it holds.
    Rows no sensor measures are left as they are."""
    n = int(ss[K_RING_N])
    head = int(ss[K_HEAD])
    first = ss[K_FIRST] != 0.0
    for j in range(N_SIG):
        pb = P_FIRST + j * N_CH
        row = int(sp[pb + C_ROW])
        if sp[pb + C_PRESENT] == 0.0:
            meas[row] = math.nan
            continue
        ring = K_RINGS + j * n
        true = meas[row]
        if first:
            for i in range(n):
                ss[ring + i] = true  # the car ran so before the first sample
        ss[ring + head] = true
        k = int(sp[pb + C_DELAY])
        delayed = ss[ring + (head - k + n) % n]
        kb = K_SIG + j * N_PS
        period = sp[pb + C_PERIOD]
        if period == 0.0 or ss[kb + K_COUNT] <= 1e-9:
            y = delayed
            if sp[pb + C_BIAS] != 0.0:
                y += sp[pb + C_BIAS]
            if sp[pb + C_NOISE] > 0.0:
                y += sp[pb + C_NOISE] * normal(ss)
            q = sp[pb + C_QUANTUM]
            if q > 0.0:
                y = q * math.floor(y / q + 0.5)
            ss[kb + K_HELD] = y
            ss[kb + K_COUNT] += period
        meas[row] = ss[kb + K_HELD]
        ss[kb + K_COUNT] -= 1.0
    ss[K_HEAD] = (head + 1) % n
    ss[K_FIRST] = 0.0


assert N_MEAS > max(row for _, _, row in SIGNALS)
