import numpy as np
import pytest
from conftest import PARKING_DESIGN

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file
from wormjax.design import build_circuit, load_task
from wormjax.dynamics import reset_potentials, simulate
from wormjax.io import read_bnn
from wormjax.tasks.legacy_parking import bind_park
from wormjax.viz import draw_circuit, plot_bifurcation, plot_traces

PARKING = PARKING_DESIGN
PNG = b"\x89PNG\r\n\x1a\n"


def test_draw_designed_and_authors_circuits(tmp_path):
    c = build_circuit(load_task(PARKING))
    fig = draw_circuit(c, tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:8] == PNG
    labels = {t.get_text() for t in fig.axes[0].texts}
    assert {"seq", "cp", "ex", "inh", "self", "back_up", "command"} <= labels
    draw_circuit(bind_park(read_bnn(authors_file("opt_1.bnn"))), tmp_path / "o.svg")
    assert b"<svg" in (tmp_path / "o.svg").read_bytes()[:400]
    with pytest.raises(ValueError, match=".png, .svg"):
        draw_circuit(c, tmp_path / "p.jpg")


def test_traces_grouped_by_role(tmp_path):
    c = read_bnn(authors_file("opt_1.bnn"))
    st, p = compile_circuit(c)
    v = np.asarray(simulate(st, p, reset_potentials(st, p), None, 0.01, n_steps=100))
    fig = plot_traces(c, v, path=tmp_path / "t.png")
    assert [a.get_ylabel().split("\n")[0] for a in fig.axes] == ["constant", "hidden"]
    with pytest.raises(ValueError, match="expected"):
        plot_traces(c, v[:, :3])


def test_bifurcation_figure(tmp_path):
    fig = plot_bifurcation(path=tmp_path / "b.png", weights=np.linspace(0.5, 3, 12))
    assert len(fig.axes) == 3 and (tmp_path / "b.png").stat().st_size > 10_000
