"""`bbm fit` mapped over Dask and Ray workers through the CLI (docs/fitting.md,
docs/distributed_fit.py): every worker process adds its fit to one shared fit file under
bbm's lock; the file ends up with every material, each as fitted.

Needs BBM (the binary; .ci/run points it at the one `cargo test` built) and dask[distributed]
and ray (.ci/run installs them in a virtual environment)."""

import importlib.util
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("distributed_fit", ROOT / "docs" / "distributed_fit.py")
distributed_fit = importlib.util.module_from_spec(spec)
spec.loader.exec_module(distributed_fit)

BBM = os.environ.get("BBM", str(ROOT / "target" / "debug" / "bbm"))
QUICK = ("--strata", "5", "--starts", "2", "--max-iterations", "300")
ROUGHNESS = [0.15, 0.2, 0.3, 0.45]


@pytest.fixture(autouse=True)
def bbm_binary(monkeypatch):
    if not os.path.exists(BBM):
        pytest.fail(f"no bbm binary at {BBM} (set BBM)")
    monkeypatch.setenv("BBM", BBM)


def jobs(output):
    model = "GGX(roughness = 0.7, albedo = 0.1)"
    return [(model, f"GGX(roughness = {a}, albedo = 0.5, eta = 1.5)", str(output), f"m{k}")
            for k, a in enumerate(ROUGHNESS)]


def check(output, reports):
    assert [r["name"] for r in reports] == [f"m{k}" for k in range(len(ROUGHNESS))]
    for r, a in zip(reports, ROUGHNESS):
        assert abs(r["parameters"]["GGX.roughness"] - a) < 1e-3, r["bsdf"]
        assert r["loss"]["value"] < 1e-6 * r["loss"]["initial"]
    lines = [l for l in output.read_text().splitlines() if l and not l.startswith("#")]
    names = sorted(l.split(" = ")[0] for l in lines)
    assert names == [f"m{k}" for k in range(len(ROUGHNESS))], lines
    # Each material reads back through bbm as FILE.fit:MATERIAL.
    for k in range(len(ROUGHNESS)):
        out = subprocess.run([BBM, "eval", f"{output}:m{k}"], input="0 0 1 0.5 0 0.866\n",
                             capture_output=True, text=True, check=True)
        assert len(out.stdout.split()) == 7


def test_dask_local_cluster(tmp_path):
    output = tmp_path / "dask.fit"
    check(output, distributed_fit.fit_with_dask(jobs(output), n_workers=2, extra=QUICK))


def test_local_ray(tmp_path):
    output = tmp_path / "ray.fit"
    check(output, distributed_fit.fit_with_ray(jobs(output), num_cpus=2, extra=QUICK))


def test_the_example_script_runs(tmp_path):
    output = tmp_path / "cli.fit"
    env = dict(os.environ, BBM_FIT_ARGS=" ".join(QUICK))
    refs = ['ngan_cooktorrance:alum-bronze']
    out = subprocess.run([sys.executable, str(ROOT / "docs" / "distributed_fit.py"), "dask", str(output),
                          "Aggregate(Lambertian(), NganCookTorrance())", *refs],
                         capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("alum-bronze: l2 "), out.stdout
    assert "alum-bronze = Aggregate(" in output.read_text()
