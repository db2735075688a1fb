"""A sweep through ``hydra/launcher=slurm`` on a real single-node SLURM cluster started on
this machine from Debian's packages (slurmctld, slurmd, munge), against the same sweep run
locally: the same config hashes and every diagnostic bit for bit, and a member refused on
the cluster reported in the sweep's table as a local one is. The cluster is stopped after.

Needs root (the daemons run as root here) and ``apt-get install slurm-wlm munge`` (the
README's test command and ``.ci/run`` install them).
"""

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

ROOT = Path(__file__).parents[1]
DAEMONS = ("slurmctld", "slurmd", "munged", "sbatch", "sinfo")
MUNGE_KEY = Path("/etc/munge/munge.key")

missing = [name for name in DAEMONS if shutil.which(name) is None]
pytestmark = [
    pytest.mark.skipif(os.geteuid() != 0, reason="the single-node SLURM runs its daemons as "
                       "root: run the suite as root (CI does)"),
    pytest.mark.skipif(bool(missing), reason="SLURM or munge is not installed ("
                       f"{', '.join(missing)} missing): apt-get install -y slurm-wlm munge"),
]

# five members of the peaks scene (seconds each); particles.n=4 is refused by the run's
# checks, a member that fails on the cluster as it fails locally
SWEEP = ["scene=peaks", "particles=lattice", "particles.n=21,25,29,33,4", "output.plot=false",
         "cache.enabled=false"]
REFUSED = "particles.n = 4 is not allowed"
# one core and 1 GB a job: the launcher's defaults (4 cores, 8 GB) do not fit a 2-core node
SLURM = ["hydra/launcher=slurm", "hydra.launcher.cpus_per_task=1", "hydra.launcher.mem_gb=1",
         "hydra.launcher.timeout_min=10"]
# attributes and variables that measure the clock or the machine (the config hash and the
# config are compared)
VARYING = ("seconds", "per_second", "per_step", "peak_memory", "platform")


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def munge_works() -> bool:
    encoded = subprocess.run(["munge", "-n"], capture_output=True)
    return encoded.returncode == 0 and subprocess.run(
        ["unmunge"], input=encoded.stdout, capture_output=True).returncode == 0


def slurm_conf(folder: Path) -> Path:
    """A one-node cluster: this machine's cores and memory, state and logs in ``folder``;
    the daemons talk over the loopback address, so the host name need not resolve."""
    host = socket.gethostname()
    memory_mib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2**20
    for name in ("state", "spool"):
        (folder / name).mkdir()
    conf = folder / "slurm.conf"
    conf.write_text(f"""\
ClusterName=sphpftest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
StateSaveLocation={folder}/state
SlurmdSpoolDir={folder}/spool
SlurmctldPidFile={folder}/slurmctld.pid
SlurmdPidFile={folder}/slurmd.pid
SlurmctldLogFile={folder}/slurmctld.log
SlurmdLogFile={folder}/slurmd.log
NodeName={host} NodeAddr=127.0.0.1 CPUs={os.cpu_count()} RealMemory={memory_mib - 512} State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
""")
    return conf


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    """Start munge (if it is not running) and the two SLURM daemons; yield the environment
    that points SLURM's commands at them; stop what was started."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher",
                        reason="hydra-submitit-launcher is not installed: pip install -e "
                        "'.[test]'")
    folder = tmp_path_factory.mktemp("slurm")
    started = []
    if not munge_works():
        if not MUNGE_KEY.is_file():  # Debian's package makes one; a bare image may not
            MUNGE_KEY.parent.mkdir(parents=True, exist_ok=True)
            MUNGE_KEY.write_bytes(os.urandom(1024))
            shutil.chown(MUNGE_KEY, "munge", "munge")
            MUNGE_KEY.chmod(0o400)
        Path("/run/munge").mkdir(parents=True, exist_ok=True)
        shutil.chown("/run/munge", "munge", "munge")
        munged = subprocess.Popen(["munged", "--foreground", "--force"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        started.append(munged)
        for _ in range(50):
            if munge_works():
                break
            time.sleep(0.1)
        assert munge_works(), "munged did not start"
    env = {**os.environ, "SLURM_CONF": str(slurm_conf(folder))}
    for daemon in (["slurmctld", "-D", "-c", "-i"], ["slurmd", "-D"]):
        started.append(subprocess.Popen(daemon, env=env, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL))
    try:
        for _ in range(300):
            state = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True,
                                   text=True).stdout.strip()
            if state == "idle":
                break
            time.sleep(0.1)
        assert state == "idle", (state, (folder / "slurmctld.log").read_text()[-2000:])
        yield env
    finally:
        for process in reversed(started):  # slurmd, slurmctld, then munged if it was ours
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def sweep(sweep_dir: Path, *launcher: str, env: dict) -> subprocess.CompletedProcess:
    # one Numba thread, as each SLURM job gets (cpus_per_task): parallel sums differ with
    # the thread count, and the comparison is bit for bit
    env = {**env, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "sphpf.run", "-m", *launcher, *SWEEP,
                           f"hydra.sweep.dir={sweep_dir}"], cwd=sweep_dir.parent, env=env,
                          capture_output=True, text=True, timeout=600)


def comparable(path: Path) -> xr.Dataset:
    ds = xr.open_dataset(path).load()
    ds = ds.drop_vars([name for name in ds.data_vars if any(w in name for w in VARYING)])
    ds.attrs = {k: v for k, v in ds.attrs.items() if not any(w in k for w in VARYING)}
    return ds


def test_a_sweep_through_slurm_equals_the_local_sweep(slurm, tmp_path):
    from sphpf.report.tables import read_runs

    start = time.perf_counter()
    local = sweep(tmp_path / "local", env=dict(os.environ))
    local_wall = time.perf_counter() - start
    start = time.perf_counter()
    cluster = sweep(tmp_path / "slurm", *SLURM, env=slurm)
    cluster_wall = time.perf_counter() - start
    print(f"sweep of {len(SWEEP[2].split(','))} members: local {local_wall:.1f} s, "
          f"through SLURM {cluster_wall:.1f} s")
    # both end with the refused member's one line, after running every other member
    for result in (local, cluster):
        assert result.returncode == 2, result.stderr[-3000:]
        assert result.stderr.strip().splitlines()[-1].startswith(f"sphpf: error: {REFUSED}")
    jobs = sorted(p.name for p in (tmp_path / "local").iterdir() if p.name.isdigit())
    assert jobs == ["0", "1", "2", "3", "4"]
    assert sorted(p.name for p in (tmp_path / "slurm").iterdir() if p.name.isdigit()) == jobs
    assert list((tmp_path / "slurm" / ".submitit").iterdir())  # it went through sbatch
    for job in jobs[:4]:
        ours = comparable(tmp_path / "slurm" / job / "result.nc")
        theirs = comparable(tmp_path / "local" / job / "result.nc")
        assert ours.attrs["config_hash"] == theirs.attrs["config_hash"]
        assert ours.attrs["numba_threads"] == theirs.attrs["numba_threads"] == 1
        assert set(ours.data_vars) == set(theirs.data_vars)
        for name in theirs.data_vars:
            assert np.array_equal(ours[name].values, theirs[name].values, equal_nan=True), \
                (job, name)
        assert ours.attrs == theirs.attrs
    # the refused member: a row with its message, as the local sweep's
    tables = {where: read_runs(tmp_path / where).set_index("run")
              for where in ("local", "slurm")}
    for table in tables.values():
        assert table.loc["4", "status"].startswith(f"ConfigError: {REFUSED}")
        assert (table.drop(index="4")["status"] == "completed").all()
        assert table.loc["4", "particles.n"] == 4
    assert list(tables["slurm"]["status"]) == list(tables["local"]["status"])


# A member past its time limit. With hydra.launcher.timeout_min=2 and signal_delay_s=20,
# SLURM's warning signal (submitit's sbatch --signal=USR2@20) is due 100 s into the job, and
# SLURM may send it up to 60 s early (man sbatch), so it comes 40 to 100 s in: submitit ends
# the job then, before sphpf writes anything, writing its result file; the limit's kill
# comes at 120 s or later. Not earlier: a signal that lands before submitit has installed
# its handler (it does so after unpickling the task, which imports sphpf: 15 s was not
# always enough on a loaded machine, with timeout_min=1 and signal_delay_s=45) kills the job
# without that file, and with accounting off (this cluster has no slurmdbd) submitit cannot
# see the job end and waits for ever. The member is a seed run far longer than that
# (t_end=100) on coarse particles.
PAST_ITS_LIMIT = ["hydra.launcher.timeout_min=2", "hydra.launcher.signal_delay_s=20",
                  "scene=seed", "narrow_band=off", "particles.spacing=0.1", "t_end=100",
                  "output.plot=false", "cache.enabled=false"]


# slow: 90 s of the default suite (a member must outlive its one-minute limit), and on a
# loaded machine SLURM's kill can come later than the launcher's 300 s wait
@pytest.mark.slow
def test_a_member_past_its_time_limit_is_reported_as_killed_by_slurm(slurm, tmp_path):
    from sphpf.report.tables import read_runs

    env = {**slurm, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    sweep_dir = tmp_path / "slurm"
    start = time.perf_counter()
    try:
        result = subprocess.run([sys.executable, "-m", "sphpf.run", "-m", *SLURM[:-1],
                                 *PAST_ITS_LIMIT, f"hydra.sweep.dir={sweep_dir}"],
                                cwd=tmp_path, env=env, capture_output=True, text=True,
                                timeout=300)
    except subprocess.TimeoutExpired:  # what the job's own logs say, to tell why
        logs = sorted((sweep_dir / ".submitit").rglob("*.*"))
        pytest.fail("the launcher still waits 300 s after submission; the job's logs:\n" +
                    "\n".join(f"{log.name}: {log.read_text()[-1500:]}" for log in logs
                               if log.suffix in (".out", ".err")))
    print(f"the member past its limit ended {time.perf_counter() - start:.1f} s after submission")
    assert result.returncode != 0
    assert not (sweep_dir / "0" / "result.nc").exists()
    status = read_runs(sweep_dir).set_index("run").loc["0", "status"]
    assert status.startswith("killed by SLURM: TIMEOUT (job "), status
    assert status.endswith("raise hydra.launcher.timeout_min (2)"), status
