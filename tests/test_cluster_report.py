"""A sweep member that SLURM killed (its time limit, scancel) is reported by what SLURM did,
read from submitit's logs of the job: member directories built from what real killed members
left on the single-node cluster of test_slurm.py (a member with timeout_min=1, one cancelled
with scancel while it ran), without a cluster."""

import pytest
import yaml

from sphpf.report.tables import read_runs

# what submitit wrote when SLURM's warning signal (sbatch --signal=USR2@120) reached a member
# with a 1-minute limit: submitit itself ends the job and writes its result pickle
SUBMITIT_TIMEOUT_OUT = "".join(line + "\n" for line in (
    "[2026-12-24 14:34:00,879][sphpf.progress][INFO] - step 600/42574 t=0.070466 tip=0.8322",
    "submitit INFO (2026-12-24 14:34:01,223) - Job has timed out. Ran 0 minutes out of "
    "requested 1 minutes.",
    "submitit WARNING (2026-12-24 14:34:01,223) - Caught signal SIGUSR2 on vm: this job is "
    "timed-out.",
    "submitit INFO (2026-12-24 14:34:01,296) - Job not requeued because: timed-out too many "
    "times."))
# what SLURM's step daemon wrote into the stderr of a member cancelled with scancel
SCANCEL_ERR = """\
srun: got SIGCONT
slurmstepd-vm: error: *** STEP 1.0 ON vm CANCELLED AT 2026-12-24T14:33:52 ***
slurmstepd-vm: error: *** JOB 1 ON vm CANCELLED AT 2026-12-24T14:33:52 ***
srun: forcing job termination
srun: error: vm: task 0: Terminated
"""
# the same daemon's line for a job past its limit that no submitit handler ended first
# (SLURM's format, as scancel's above with its reason)
TIME_LIMIT_ERR = "slurmstepd-vm: error: *** JOB 7 ON vm CANCELLED AT 2026-12-24T15:02:10 " \
    "DUE TO TIME LIMIT ***\n"


def killed_member(sweep, num: int, job_id: str, err: str = "", out: str = "") -> None:
    """A member directory as Hydra's submitit launcher leaves it when the job dies before
    sphpf writes anything: ``.hydra/`` and ``run.log``; the job's logs under ``.submitit``."""
    run = sweep / str(num)
    (run / ".hydra").mkdir(parents=True)
    hydra = {"hydra": {
        "launcher": {"submitit_folder": "${hydra.sweep.dir}/.submitit/%j", "timeout_min": 1,
                     "mem_gb": 1, "_target_": "hydra_plugins.hydra_submitit_launcher."
                     "submitit_launcher.SlurmLauncher"},
        "sweep": {"dir": "multirun/${now:%Y-%m-%d_%H-%M-%S}", "subdir": "${hydra.job.num}"},
        "job": {"name": "run", "id": job_id, "num": num}}}
    (run / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump(hydra))
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump(
        {"scene": {"name": "seed"}, "t_end": 5.0, "kernel": {"family": "rbf_ge"}}))
    (run / "run.log").write_text("[2026-12-24 14:33:49,959][sphpf.runner][INFO] - scene seed\n")
    logs = sweep / ".submitit" / job_id
    logs.mkdir(parents=True)
    for stream, text in (("err", err), ("out", out)):
        if text:
            (logs / f"{job_id}_0_log.{stream}").write_text(text)


@pytest.mark.parametrize("job_id,err,out,status", [
    ("1_0", "", SUBMITIT_TIMEOUT_OUT,
     "killed by SLURM: TIMEOUT (job 1_0, after 0 of its 1 minutes; submitit ended it at "
     "SLURM's warning signal): raise hydra.launcher.timeout_min (1)"),
    ("1_1", SCANCEL_ERR, "",
     "killed by SLURM: CANCELLED at 2026-12-24T14:33:52 (job 1_1): scancel, or an "
     "administrator"),
    ("7", TIME_LIMIT_ERR, "",
     "killed by SLURM: TIMEOUT at 2026-12-24T15:02:10 (job 7): raise "
     "hydra.launcher.timeout_min (1)"),
    ("8", "slurmstepd: error: Detected 1 oom_kill event in StepId=8.0. Some of the step "
     "tasks have been OOM Killed.\n", "",
     "killed by SLURM: OUT_OF_MEMORY (job 8): raise hydra.launcher.mem_gb (1)"),
    ("9", "", "", "no result file (SLURM job 9: no submitit log in {sweep}/.submitit/9)"),
])
def test_a_member_killed_by_slurm_is_reported_by_what_slurm_did(tmp_path, job_id, err, out,
                                                                 status):
    sweep = tmp_path / "sweep"
    killed_member(sweep, 0, job_id, err, out)
    table = read_runs(sweep).set_index("run")
    assert table.loc["0", "status"] == status.format(sweep=sweep)
    assert table.loc["0", "t_end"] == 5.0  # its config, from Hydra's saved config


def test_a_local_member_with_no_result_is_still_no_result_file(tmp_path):
    # started by Hydra (its .hydra/), killed before it wrote anything, not through submitit
    run = tmp_path / "sweep" / "0"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump(
        {"hydra": {"launcher": {"_target_": "hydra._internal.core_plugins.basic_launcher."
                                "BasicLauncher"}, "job": {"id": "???", "num": 0}}}))
    assert read_runs(tmp_path / "sweep").loc[0, "status"] == "no result file"
