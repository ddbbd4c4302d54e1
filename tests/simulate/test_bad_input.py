"""Bad input: one line naming the value and the fix, exit 2, nothing half-written."""

import inspect

import numpy as np
import pytest

from granimpact.cli import main
from granimpact.errors import InputError
from simulate import (
    Bed,
    BedConfig,
    ContactModel,
    DropConfig,
    ProjectileConfig,
    SettleConfig,
    get_preset,
    run_drop,
)


def _cli(capsys, *args):
    rc = main(list(args))
    err = capsys.readouterr().err
    return rc, err


@pytest.mark.parametrize("args, words", [
    (["--v0", "-1"], ["v0", "-1", ">= 0"]),
    (["--v0", "1", "--dt", "0"], ["dt", "> 0"]),
    (["--v0", "1", "--dt", "5e-4"], ["unstable", "stable limit", "1e-06"]),
    (["--v0", "1", "--preset", "moon"], ["unknown preset", "moon", "paper"]),
    (["--v0", "1", "--duration", "0.1", "--snapshots", "0.02,0.2"], ["0.2", "beyond"]),
    (["--v0", "1", "--snapshots", "0.02,abc"], ["--snapshots", "abc"]),
])
def test_cli_rejects_bad_values(capsys, tmp_path, args, words):
    out = tmp_path / "run"
    preset = [] if "--preset" in args else ["--preset", "tiny"]
    rc, err = _cli(capsys, "simulate", *args, *preset, "--out", str(out), "--no-progress")
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    for w in words:
        assert w in lines[0]
    assert not out.exists()  # nothing half-written
    assert list(tmp_path.iterdir()) == []


def _bed_file(tmp_path, x, y, r):
    n = len(x)
    bed = Bed(x_m=np.array(x, float), y_m=np.array(y, float), r_m=np.array(r, float),
              m_kg=np.full(n, 0.049e-3), config=BedConfig(n_small=n, n_large=0, width_m=0.05))
    path = tmp_path / "bed.npz"
    bed.save(path)
    return path


def test_overlapping_bed_is_rejected(capsys, tmp_path):
    bed = _bed_file(tmp_path, [0.01, 0.012, 0.03], [0.003, 0.003, 0.003], [2.28e-3] * 3)
    rc, err = _cli(capsys, "simulate", "--v0", "1", "--bed", str(bed), "--preset", "tiny",
                   "--out", str(tmp_path / "run"), "--no-progress")
    assert rc == 2 and "overlap" in err and "grains 0 and 1" in err
    assert not (tmp_path / "run").exists()


def test_out_of_box_bed_is_rejected(tmp_path):
    bed = _bed_file(tmp_path, [0.01, 0.06], [0.003, 0.003], [2.28e-3] * 2)
    with pytest.raises(InputError, match="grain 1 .* outside the box"):
        run_drop(1.0, bed=bed, preset="tiny", progress=False)


def test_configuration_is_validated_at_construction():
    with pytest.raises(InputError, match="mu"):
        ContactModel(mu=-0.1)
    with pytest.raises(InputError, match="damping"):
        ContactModel(damping="both")
    with pytest.raises(InputError, match="n_small"):
        BedConfig(n_small=-3)
    with pytest.raises(InputError, match="record_interval_s"):
        DropConfig(v0_m_s=1.0, record_interval_s=1.5e-6)
    with pytest.raises(InputError, match="unknown preset"):
        get_preset("lunar")
    assert issubclass(InputError, ValueError)


def test_existing_run_is_kept_when_a_new_one_fails(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "trajectory.csv").write_text("old")
    with pytest.raises(InputError):
        run_drop(-2.0, out=out, preset="tiny", progress=False)
    assert (out / "trajectory.csv").read_text() == "old"


# --- a string where a number belongs: InputError naming it, for every public function ----

def _numeric(fn, *, extra=(), other=()):
    """The parameters of ``fn`` that take numbers: a numeric default, or named in ``extra``.

    Every other parameter must be named in ``other``, so that a new parameter is
    classified here before it can slip past these tests.
    """
    sig = inspect.signature(fn)
    out = []
    for p in sig.parameters.values():
        if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL) or p.name == "self":
            continue
        d = p.default
        if p.name in extra or (isinstance(d, (int, float)) and not isinstance(d, bool)):
            out.append(p.name)
        else:
            assert p.name in other, f"{fn.__qualname__}: classify parameter {p.name!r}"
    return out


def _rejects(fn, name, *args, **kwargs):
    """``fn(*args, **kwargs)`` raises InputError naming ``name`` and the value 'abc'."""
    with pytest.raises(InputError) as exc:
        fn(*args, **kwargs)
    msg = str(exc.value)
    assert "abc" in msg and name.split("_")[0] in msg, msg
    assert len(msg.splitlines()) == 1


def _bad(name):
    """'abc' in the shape the parameter takes."""
    if name in ("snapshot_times_s", "x", "y", "r", "m", "vx", "vy", "omega"):
        return ["abc"]
    if name == "contact_windows_s":
        return [("abc", 0.1)]
    return "abc"


_TINY = (np.array([0.01, 0.02]), np.array([0.003, 0.003]), np.full(2, 2.28e-3),
         np.full(2, 0.049e-3))

CONFIGS = [
    (ContactModel, {}, (), ("damping", "tangential")),
    (BedConfig, {}, (), ()),
    (ProjectileConfig, {}, (), ()),
    (SettleConfig, {}, (), ("tangential",)),
    (DropConfig, {"v0_m_s": 1.0}, ("v0_m_s", "snapshot_times_s", "contact_windows_s"),
     ("v0_at",)),
]


@pytest.mark.parametrize("cls, valid, extra, other", CONFIGS, ids=lambda c: getattr(
    c, "__name__", ""))
def test_configurations_reject_a_string_for_a_number(cls, valid, extra, other):
    names = _numeric(cls, extra=extra, other=other)
    assert names
    for name in names:
        _rejects(cls, name, **{**valid, name: _bad(name)})


def test_engine_and_runs_reject_a_string_for_a_number(tmp_path):
    from simulate import (
        Simulation,
        bench,
        binary_collision,
        check_bed,
        prepare_bed,
        prepare_preset_bed,
        render_footage,
    )

    x, y, r, m = _TINY
    kw = {"width_m": 0.05}
    names = _numeric(Simulation, extra=("x", "y", "r", "m", "vx", "vy", "omega", "width_m"),
                     other=("model", "walls", "projectile"))
    for name in names:
        args = dict(zip("xyrm", (x, y, r, m)), **kw)
        _rejects(Simulation, name, **{**args, name: _bad(name)})
    sim = Simulation(x, y, r, m, **kw)
    for name in _numeric(sim.advance, extra=("n_steps",), other=("record_contacts",)):
        _rejects(sim.advance, name, **{"n_steps": 1, name: "abc"})
    for name in _numeric(binary_collision, extra=("v", "m_r", "k", "gamma_n"),
                         other=("symmetric",)):
        args = {"v": 1.0, "m_r": 3e-5, "k": 3.2e3, "gamma_n": 1e4}
        _rejects(binary_collision, name, **{**args, name: "abc"})
    bed = Bed(x_m=x, y_m=y, r_m=r, m_kg=m, config=BedConfig(n_small=2, n_large=0, width_m=0.05))
    for name in _numeric(check_bed, other=("bed", "where")):
        _rejects(check_bed, name, bed, **{name: "abc"})
    for fn, other in ((prepare_bed, ("config", "model", "settle_cfg", "cache", "cache_path",
                                      "progress")),
                      (prepare_preset_bed, ("preset", "out", "cache", "progress"))):
        for name in _numeric(fn, other=other):
            _rejects(fn, name, **{name: "abc"}, progress=False)
    for name in _numeric(run_drop, extra=("v0_m_s", "snapshot_times_s", "contact_windows_s",
                                          "k_N_per_m", "gamma_n_per_s", "gamma_s_per_s", "mu"),
                         other=("out", "preset", "damping", "tangential", "bed", "progress",
                                "cache", "v0_at")):
        args = {"v0_m_s": 1.0, "preset": "tiny", "progress": False}
        _rejects(run_drop, name, **{**args, name: _bad(name)})
    for name in _numeric(bench, extra=("threads", "grains"), other=("preset",)):
        _rejects(bench, name, **{name: "abc"})
    for name in _numeric(render_footage, other=("run", "out", "overwrite", "progress")):
        _rejects(render_footage, name, tmp_path / "none", tmp_path / "v.avi",
                 **{name: "abc"}, progress=False)
    assert list(tmp_path.iterdir()) == []  # nothing was written
