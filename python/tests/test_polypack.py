"""polypack from Python: the same bits as the CLI, arrays that agree with the CSV files,
bad input refused without touching the output directory."""

import pathlib
import subprocess
import os

import numpy as np
import pytest

import polypack

HOST = os.environ.get("POLYPACK_HOST", "host")
SMALL = dict(particles=120, force=True, quiet=True, damping_ratio_cap=1)


def test_pack_gives_the_cli_bits_and_consistent_arrays(tmp_path):
    p = polypack.pack(tmp_path / "py", alpha=2, seed=3, **SMALL)
    n = 120
    assert p.positions.shape == (n, 3) and p.radii.shape == (n,)
    assert p.classes.shape == (n,) and p.contact_number.shape == (n,)
    assert p.pairs.shape[1] == 2 and p.overlap.shape == p.normal_force.shape == (len(p.pairs),)
    assert p.alpha == 2.0 and p.seed == 3 and len(p.state_hash) == 16
    # The class diameters are d_min .. alpha d_min, and every radius is half of one.
    assert np.isclose(p.class_diameters.min(), p.d_min)
    assert np.isclose(p.class_diameters.max(), 2 * p.d_min)
    assert np.allclose(2 * p.radii, p.class_diameters[p.classes])
    # Each contact counted from both ends: the contact numbers are the pair list's degrees.
    degree = np.bincount(p.pairs[:, 0], minlength=n)
    inner = p.pairs[p.pairs[:, 1] >= 0]
    degree += np.bincount(inner[:, 1], minlength=n)
    assert np.array_equal(degree, p.contact_number)
    assert p.summary["particles"] == n and 0.5 < p.summary["phi"] < 0.7
    # The same inputs through the command line: the same state hash.
    cli = subprocess.run(
        [HOST, "run", "--alpha", "2", "--seed", "3", "--particles", "120", "--force",
         "--quiet", "--damping-ratio-cap", "1", "--out", str(tmp_path / "cli")],
        capture_output=True, text=True, check=True)
    assert cli.stdout.strip().splitlines()[-1].rsplit(",", 1)[1] == p.state_hash
    again = polypack.read(tmp_path / "cli" / "alpha-2")
    assert again.state_hash == p.state_hash
    assert np.array_equal(again.positions, p.positions)


def test_a_size_distribution_through_python(tmp_path):
    p = polypack.pack(tmp_path / "ln", psd="lognormal:d50=1e-3,sigma=0.2", psd_classes=3,
                      **SMALL)
    assert len(p.class_diameters) == 3
    assert p.directory.name == "psd"
    assert 1e-3 * np.exp(-3 * 0.2) < p.d_min < 1e-3


def test_bad_input_raises_and_leaves_the_directory_alone(tmp_path):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "mine.txt").write_text("precious")
    with pytest.raises(polypack.PolypackError, match="alpha = 0.5") as e:
        polypack.pack(out, alpha=0.5)
    assert e.value.code == 2
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]


def test_ctrl_c_stops_at_a_check_with_a_checkpoint(tmp_path):
    """SIGINT (Ctrl-C) during pack(): the run stops at its next check, writes its checkpoint
    (so a rerun resumes) and raises KeyboardInterrupt; the interpreter stays usable."""
    import signal
    import sys
    import time

    out = tmp_path / "stopped"
    script = (
        # As an interactive interpreter has it: a child of a background job starts with
        # SIGINT ignored, and Python then leaves it ignored.
        "import signal, sys, polypack\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "try:\n"
        f"    polypack.pack({str(out)!r}, particles=3000, quiet=True)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(0)\n"
        "sys.exit(1)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    checkpoint = out / "alpha-1" / "checkpoint.bin"
    deadline = time.time() + 120
    while not checkpoint.exists() and time.time() < deadline:
        time.sleep(0.2)
    assert checkpoint.exists(), "no checkpoint written within 120 s"
    child.send_signal(signal.SIGINT)
    stdout, _ = child.communicate(timeout=120)
    assert child.returncode == 0 and "interrupted" in stdout
    assert checkpoint.exists() and not (out / "alpha-1" / "result.csv").exists()
