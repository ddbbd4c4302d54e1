"""Bad input: one line naming the value and the fix, exit 2, nothing half-written."""

import numpy as np
import pytest

from granimpact.cli import main
from granimpact.errors import InputError
from simulate import Bed, BedConfig, ContactModel, DropConfig, get_preset, run_drop


def _cli(capsys, *args):
    rc = main(list(args))
    err = capsys.readouterr().err
    return rc, err


@pytest.mark.parametrize("args, words", [
    (["--v0", "-1"], ["v0", "-1", ">= 0"]),
    (["--v0", "1", "--dt", "0"], ["dt", "> 0"]),
    (["--v0", "1", "--dt", "5e-4"], ["unstable", "stable limit", "1e-6"]),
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
