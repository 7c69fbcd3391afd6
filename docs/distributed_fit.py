"""Map `bbm fit` over the workers of Dask or Ray: one CLI process per (model, reference) job.

bbm has no scheduler of its own; this runs the command line on each worker, which needs only
the `bbm` binary on the workers' PATH (or BBM=/path/to/bbm). Every process adds its fit to the
shared fit file under bbm's file lock and returns its JSON report.

    python3 docs/distributed_fit.py dask OUT.fit MODEL REFERENCE [REFERENCE ...]
    python3 docs/distributed_fit.py ray  OUT.fit MODEL REFERENCE [REFERENCE ...]

Options of `bbm fit` can be passed through BBM_FIT_ARGS (e.g. "--loss e2 --starts 8").
"""

import json
import os
import shlex
import subprocess
import sys


def bbm_fit(model, reference, output, name=None, threads=1, extra=()):
    """Run one fit; return its JSON report (raises with bbm's message on failure)."""
    cmd = [os.environ.get("BBM", "bbm"), "fit", model, "--to", reference, "-o", output,
           "--threads", str(threads), "--json", "-q", *extra]
    if name is not None:
        cmd += ["--name", name]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"bbm fit failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout)["fits"][0]


def fit_with_dask(jobs, n_workers=2, extra=()):
    """jobs: (model, reference, output, name) tuples; the reports in job order."""
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        futures = [client.submit(bbm_fit, m, r, o, n, 1, tuple(extra), pure=False)
                   for m, r, o, n in jobs]
        return client.gather(futures)


def fit_with_ray(jobs, num_cpus=2, extra=()):
    """jobs: (model, reference, output, name) tuples; the reports in job order."""
    import ray

    ray.init(num_cpus=num_cpus, include_dashboard=False, ignore_reinit_error=True)
    try:
        remote = ray.remote(num_cpus=1)(bbm_fit)
        return ray.get([remote.remote(m, r, o, n, 1, tuple(extra)) for m, r, o, n in jobs])
    finally:
        ray.shutdown()


def main(argv):
    if len(argv) < 5 or argv[1] not in ("dask", "ray"):
        print(__doc__, file=sys.stderr)
        return 2
    engine, output, model, references = argv[1], argv[2], argv[3], argv[4:]
    extra = shlex.split(os.environ.get("BBM_FIT_ARGS", ""))
    jobs = [(model, r, output, None) for r in references]
    run = fit_with_dask if engine == "dask" else fit_with_ray
    for report in run(jobs, extra=extra):
        print(f"{report['name']}: {report['loss']['kind']} {report['loss']['value']:.6e}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
