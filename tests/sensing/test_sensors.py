"""The sensor models: what each channel does to its row of the measurement vector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evdiff.models.layout import M_AX, M_AY, M_BETA, M_DELTA, M_R, M_SOG, M_T, M_VX, M_W1, N_MEAS
from evdiff.sensing.sensors import SensorChannel, Sensors, initial_state, load_sensors, pack, sense

TS = 1e-3


def _run(sensors, signal, row=M_R, ts=TS):
    """The sensed values of ``row`` when the true value follows ``signal`` (one per sample)."""
    sp = pack(sensors, ts)
    ss = initial_state(sp)
    out = np.empty(len(signal))
    for k, v in enumerate(signal):
        meas = np.zeros(N_MEAS)
        meas[row] = v
        sense(sp, ss, meas)
        out[k] = meas[row]
    return out


def test_ideal_is_the_identity():
    """With the ideal preset every row leaves the sensors exactly as it entered (the
    paper's perfect measurement), bit for bit, over a varied random trajectory."""
    sp = pack(load_sensors("ideal"), TS)
    ss = initial_state(sp)
    rng = np.random.default_rng(3)
    for _ in range(500):
        meas = rng.normal(size=N_MEAS)
        before = meas.copy()
        sense(sp, ss, meas)
        assert np.array_equal(meas, before)


def test_noise_has_the_set_std_and_zero_mean():
    """Over n samples the mean of unit-variance noise lies within 4 sigma/sqrt(n) of zero and
    the std within 4 sigma/sqrt(2n) of the set value (the estimators' sampling spread)."""
    n, std = 40_000, 0.3
    y = _run(Sensors(yaw_rate=SensorChannel(noise_std=std)), np.full(n, 1.0))
    assert abs(y.mean() - 1.0) < 4 * std / math.sqrt(n)
    assert abs(y.std() - std) < 4 * std / math.sqrt(2 * n)


def test_bias_shifts_the_mean():
    """A bias of 0.1 moves the mean of a noisy channel by 0.1 (within 4 sigma/sqrt(n))."""
    n, std = 20_000, 0.05
    y = _run(Sensors(ay=SensorChannel(noise_std=std, bias=0.1)), np.full(n, 2.0), row=M_AY)
    assert abs(y.mean() - 2.1) < 4 * std / math.sqrt(n)


@pytest.mark.parametrize("k", [1, 7, 100])
def test_delay_shifts_a_ramp_by_exactly_k_samples(k):
    """A delay of k ts gives out[n] = ramp[n - k] (the first value before the ramp started)."""
    ramp = np.arange(300, dtype=float)
    y = _run(Sensors(steer=SensorChannel(delay_s=k * TS)), ramp, row=M_DELTA)
    assert np.array_equal(y[k:], ramp[:-k])
    assert np.all(y[:k] == ramp[0])


def test_a_100_Hz_channel_at_1_kHz_holds_each_value_10_samples():
    """The sensor samples every 10th controller sample and holds in between."""
    ramp = np.arange(200, dtype=float)
    y = _run(Sensors(wheel_speed=SensorChannel(rate_Hz=100)), ramp, row=M_W1 + 2)
    assert np.array_equal(y, np.repeat(ramp[::10], 10))


def test_quantisation_rounds_to_the_quantum():
    """Each output is the nearest multiple of the quantum (a ramp through several steps)."""
    x = np.linspace(-1.0, 1.0, 1001)
    q = 0.07
    y = _run(Sensors(ax=SensorChannel(quantum=q)), x, row=M_AX)
    assert np.allclose(y / q, np.round(y / q), atol=1e-9)
    assert np.all(np.abs(y - x) <= q / 2 + 1e-12)


def test_the_same_seed_gives_the_same_output_another_seed_another():
    """The generator is the kernel's own: a seed fixes the noise bit for bit."""
    auto = load_sensors("automotive")
    x = np.linspace(0, 1, 500)
    a = _run(auto, x)
    b = _run(auto, x)
    c = _run(auto.model_copy(update={"seed": auto.seed + 1}), x)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_other_rows_are_untouched_and_no_gnss_reads_nan():
    """Rows no sensor measures (time, vx, beta) pass unchanged; without a GNSS the speed over
    ground is NaN, so the true value cannot be used by mistake."""
    s = load_sensors("automotive").model_copy(update={"speed_over_ground": None})
    sp = pack(s, TS)
    ss = initial_state(sp)
    meas = np.arange(N_MEAS, dtype=float) + 1.0
    before = meas.copy()
    sense(sp, ss, meas)
    for row in (M_T, M_VX, M_BETA):
        assert meas[row] == before[row]
    assert math.isnan(meas[M_SOG])


@pytest.mark.parametrize("channel, values, words", [
    ("yaw_rate", {"noise_std": -0.1}, "noise_std"),
    ("ay", {"bias": float("nan")}, "bias"),
    ("steer", {"quantum": -1.0}, "quantum"),
])
def test_bad_values_give_one_error_naming_the_channel(channel, values, words):
    """A negative noise, a NaN, a negative quantum: refused naming the channel and setting."""
    with pytest.raises(ValueError, match=f"channel '{channel}'.*{words}"):
        load_sensors({channel: values})


def test_a_delay_that_is_not_a_multiple_of_ts_is_refused():
    """2.5 ms at ts = 1 ms cannot be a delay line: the error names the channel and ts."""
    with pytest.raises(ValueError, match=r"channel 'ax'.*whole multiple.*ts = 0.001"):
        pack(Sensors(ax=SensorChannel(delay_s=0.0025)), TS)
    with pytest.raises(ValueError, match=r"channel 'steer'.*longer than 100"):
        pack(Sensors(steer=SensorChannel(delay_s=0.2)), TS)


def test_the_automotive_preset_loads_and_every_value_has_a_reason():
    """The preset is valid, has a GNSS, and each value line in the file carries a comment."""
    from evdiff.sensing.sensors import PRESETS

    s = load_sensors("automotive")
    assert s.speed_over_ground is not None and s.yaw_rate.bias != 0
    for line in (PRESETS / "automotive.yaml").read_text().splitlines():
        if ":" in line and not line.lstrip().startswith("#") and line.split(":", 1)[1].strip():
            assert "#" in line, line


@pytest.mark.parametrize("content, words", [
    (b"\x00\x01\xfe\xff binary", r"s\.yaml.*(binary|UTF-8)"),
    (b"yaw_rate: {noise_std: 0.1}\nyaw_rate: {noise_std: 0.2}\n", r"s\.yaml.*lines 1 and 2.*twice"),
    (b"ay: {bias: .nan}\n", r"s\.yaml.*channel 'ay'.*bias"),
    (b"- a\n- list\n", r"s\.yaml.*mapping"),
])
def test_a_bad_sensors_file_is_one_input_error_naming_the_file(tmp_path, content, words):
    """A sensors file goes through the same YAML layer as vehicle files: a binary file, a key
    given twice, a NaN or a file that is not a mapping of channels is one EvdiffInputError
    that names the file (the CLI prints it as one line), never a traceback."""
    from evdiff.errors import EvdiffInputError

    f = tmp_path / "s.yaml"
    f.write_bytes(content)
    with pytest.raises(EvdiffInputError, match=words):
        load_sensors(f)
