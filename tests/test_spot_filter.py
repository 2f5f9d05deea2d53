import jax
import jax.numpy as jnp
import numpy as np
import pytest

from wormjax.tasks.parking.spot_filter import filter_init, filter_update, spot_found


def run(ranges, window):
    def tick(h, r):
        h, f = filter_update(h, r)
        return h, f

    _, out = jax.lax.scan(tick, filter_init(window), jnp.asarray(ranges, jnp.float32))
    return np.asarray(out)


def test_spot_is_flagged_only_after_a_full_window_of_free_space():
    cars, spot = [0.55] * 20, [3.0] * 30
    ranges = cars + spot + cars
    out = run(ranges, window=10)
    flags = np.asarray(spot_found(out, 1.0))
    assert not flags[:29].any()  # window not yet all free
    assert flags[29:50].all()  # 10th free sample onwards, while in the spot
    assert not flags[50:].any()  # the next car ends it at once


def test_gaps_and_noise_do_not_trigger():
    rng = np.random.default_rng(0)
    ranges = 0.55 + 0.02 * rng.normal(size=200)
    ranges[::17] = 3.0  # single-ray gaps between cars
    assert not spot_found(run(ranges, 5), 1.0).any()


def test_bad_window():
    with pytest.raises(ValueError, match="window"):
        filter_init(0)
