"""How a sweep member run through ``hydra/launcher=slurm`` ended when SLURM ended it: read from
the logs submitit keeps of the job, for the report's ``status`` (a run SLURM killed leaves no
result file and no ``error.txt``: its process did not get to write them).

Hydra's ``.hydra/hydra.yaml`` in the member's directory names the job (``hydra.job.id``, e.g.
``12_3``: array job 12, task 3) and where submitit keeps its logs
(``hydra.launcher.submitit_folder``, ``${hydra.sweep.dir}/.submitit/%j`` by default, the
sweep directory being the member's parent). SLURM's
step daemon writes why it killed a job into the job's stderr
(``slurmstepd: error: *** JOB 13 ON node CANCELLED AT 2026-12-24T14:33:52 DUE TO TIME LIMIT
***``); submitit ends a job itself at SLURM's warning signal before the time limit
(``Job has timed out. Ran 0 minutes out of requested 1 minutes.``). The accounting database
(``sacct``) would say the same, but a cluster need not keep one; the logs are in the sweep.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

# slurmstepd's line, and its reasons as sacct names the job state
KILLED = re.compile(r"\*\*\* (?:JOB|STEP) [\d.]+ ON \S+ CANCELLED AT (\S+)"
                    r"(?: DUE TO ([A-Z ]+?))? \*\*\*")
STATES = {None: "CANCELLED", "TIME LIMIT": "TIMEOUT", "PREEMPTION": "PREEMPTED",
          "NODE FAILURE": "NODE_FAIL"}
SUBMITIT_TIMEOUT = re.compile(r"Job has timed out\. Ran (\d+) minutes out of requested (\d+) "
                              r"minutes")
OUT_OF_MEMORY = re.compile(r"oom[-_ ]kill", re.IGNORECASE)


def job_logs(run: Path) -> tuple[str, dict] | None:
    """A SLURM member's job id and launcher settings, and the text of its submitit logs
    (stderr, then stdout); None for a run that did not go through submitit."""
    saved = run / ".hydra" / "hydra.yaml"
    try:
        hydra = (yaml.safe_load(saved.read_text()) or {}).get("hydra", {})
    except (OSError, yaml.YAMLError):
        return None
    launcher, job_id = hydra.get("launcher") or {}, str(hydra.get("job", {}).get("id", ""))
    folder = launcher.get("submitit_folder")
    if "submitit" not in str(launcher.get("_target_", "")) or not folder or not job_id:
        return None
    # the member's directory is <sweep dir>/<hydra.job.num> (conf/config.yaml's sweep.subdir);
    # the saved sweep dir may hold an unresolved ${now:...}
    folder = Path(str(folder).replace("${hydra.sweep.dir}", str(run.parent))
                  .replace("%j", job_id))
    text = ""
    for stream in ("err", "out"):
        log = folder / f"{job_id}_0_log.{stream}"
        if log.is_file():
            text += log.read_text(errors="replace")
    return job_id, {"text": text, "folder": folder, "launcher": launcher}


def slurm_end(run: Path) -> str | None:
    """``killed by SLURM: <STATE> ...`` for a member SLURM (or submitit at SLURM's signal)
    ended, ``SLURM job <id>: ...`` when its logs do not say why; None for a run that did not
    go through submitit."""
    found = job_logs(run)
    if found is None:
        return None
    job_id, logs = found
    text, launcher = logs["text"], logs["launcher"]
    timed_out = SUBMITIT_TIMEOUT.search(text)
    if timed_out:
        return (f"killed by SLURM: TIMEOUT (job {job_id}, after {timed_out.group(1)} of its "
                f"{timed_out.group(2)} minutes; submitit ended it at SLURM's warning signal): "
                f"raise hydra.launcher.timeout_min ({launcher.get('timeout_min')})")
    killed = KILLED.search(text)
    if killed:
        state = STATES.get(killed.group(2), killed.group(2) or "CANCELLED")
        hint = {"TIMEOUT": f": raise hydra.launcher.timeout_min ({launcher.get('timeout_min')})",
                "CANCELLED": ": scancel, or an administrator"}.get(state, "")
        return f"killed by SLURM: {state} at {killed.group(1)} (job {job_id}){hint}"
    if OUT_OF_MEMORY.search(text):
        return (f"killed by SLURM: OUT_OF_MEMORY (job {job_id}): raise hydra.launcher.mem_gb "
                f"({launcher.get('mem_gb')})")
    if not text:
        return f"no result file (SLURM job {job_id}: no submitit log in {logs['folder']})"
    last = text.strip().splitlines()[-1]
    return f"no result file (SLURM job {job_id}; its log ends: {last})"
