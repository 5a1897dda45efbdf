#!/usr/bin/python3
"""The worker job array (deploy/slurm/granular-workers.sbatch) under a real Slurm cluster.

A granular-server on 127.0.0.1 with a fresh data folder, two workers as a Slurm job array, one
small study of two runs. When one worker's run is in its shear, that worker's array task is
scancel'ed: the worker must checkpoint and hand the run back (the server requeues it at once, not
when its lease runs out), the study must then end with both runs SUCCEEDED, the handed-back run
resumed by another worker from the checkpoint it was stopped at, and the last worker must leave
by itself once nothing is queued (--exit-when-idle), its job ending and its files removed.

Opt-in: skipped (exit 77, ctest's SKIP_RETURN_CODE) where no Slurm cluster answers sinfo;
deploy/slurm/setup-local-cluster.sh makes one on this machine. By hand:

    /usr/bin/python3 tests/slurm/slurm_cluster_test.py     # binaries of build/ by default

The programs come from GRANULAR_SERVER_BIN, GRANULAR_WORKER_BIN, GRANULAR_CLIENT_BIN (ctest sets
them) or else build/ of this repository; GRANULAR_SLURM_KEEP=1 keeps the temporary folder (logs,
the server's data). Only the standard library: /usr/bin/python3 is Debian's, any python3 will do.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SBATCH_SCRIPT = os.path.join(REPO, "deploy", "slurm", "granular-workers.sbatch")
# The whole test ends by itself well before ctest's TIMEOUT would SIGKILL it (and skip the
# clean-up that cancels its jobs).
DEADLINE_SECONDS = 300
IDLE_SECONDS = 15
# Two runs, one per worker; long enough in shear that the run is still going when its worker is
# cancelled, short enough for about a minute on two cores.
STUDY = {
    "name": "slurm job array",
    "case": "A",
    "sizeSpans": [0.0, 0.5],
    "lambdaMin": 1,
    "lambdaMax": 2,
    "particles": 100,
    "inertialNumber": 0.02,
    "targetStrain": 1.0,
    "seeds": [1],
    "output": {"outputEveryStrain": 0.01, "checkpointEveryStrain": 0.05},
}
CANCEL_AT_STRAIN = 0.1

started = time.monotonic()


def log(message):
    print(f"[{time.monotonic() - started:6.1f} s] {message}", flush=True)


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def run(args, timeout=60, check_rc=True):
    p = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    if check_rc and p.returncode != 0:
        raise Failure(f"{' '.join(args)} exited {p.returncode}: {p.stderr.strip()}")
    return p.stdout


def eventually(what, predicate, timeout, period=0.5, deadline=True):
    """Polls until predicate() returns a true value, which it returns; fails after timeout.

    deadline=False: the test's own DEADLINE_SECONDS does not cut the wait short (the clean-up's
    waits for its cancelled jobs, which come after the deadline when the test failed on it)."""
    limit = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > limit:
            raise Failure(f"timed out after {timeout} s waiting for {what}")
        if deadline and time.monotonic() - started > DEADLINE_SECONDS:
            raise Failure(f"the test ran past {DEADLINE_SECONDS} s waiting for {what}")
        time.sleep(period)


def read(path):
    try:
        with open(path, errors="replace") as f:
            return f.read()
    except FileNotFoundError:
        return ""


# Flags sinfo appends to a node state (%T) that say the node cannot take a job now: not
# responding (*), powered off (~), powering up (#), powering down (%). A node "idle*" is one whose
# slurmd is gone: a job sent there would never start.
UNUSABLE_FLAGS = set("*~#%")
STATE_FLAGS = "*~#!%$@^-"


def usable_state(state):
    """Whether a node in sinfo's state `state` (such as idle, mixed+cloud, idle*) can run a job."""
    for part in state.split("+"):
        if UNUSABLE_FLAGS & set(part[len(part.rstrip(STATE_FLAGS)):]):
            return False
    return state.split("+")[0].rstrip(STATE_FLAGS) in ("idle", "mixed", "allocated", "completing")


def cluster_answers():
    """The first node state sinfo reports that can run jobs, or None."""
    if shutil.which("sinfo") is None or shutil.which("sbatch") is None:
        return None
    try:
        p = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, timeout=20)
    except subprocess.TimeoutExpired:
        return None
    if p.returncode != 0:
        return None
    for state in p.stdout.split():
        if usable_state(state):
            return state
    return None


def binary(env, *parts):
    path = os.environ.get(env) or os.path.join(REPO, "build", *parts)
    check(os.access(path, os.X_OK), f"{path} is not an executable ({env}; build it first)")
    return path


class Test:
    def __init__(self):
        self.server_bin = binary("GRANULAR_SERVER_BIN", "server", "granular-server")
        self.worker_bin = binary("GRANULAR_WORKER_BIN", "worker", "granular-worker")
        self.client_bin = binary("GRANULAR_CLIENT_BIN", "client", "granular")
        self.dir = tempfile.mkdtemp(prefix="granular-slurm-test.")
        self.jobs = []
        self.server = None
        self.address = None

    # --- the pieces -------------------------------------------------------------------------

    def start_server(self):
        data = os.path.join(self.dir, "data")
        os.makedirs(data)
        port_file = os.path.join(self.dir, "port")
        self.server_log = os.path.join(self.dir, "server.log")
        # A long lease: the hand-back, not an expiry, must requeue the cancelled worker's run.
        # Heartbeats every second, so the progress the test waits on is fresh.
        self.server = subprocess.Popen(
            [self.server_bin, "--listen", "127.0.0.1:0", "--port-file", port_file,
             "--data", data, "--lease-seconds", "120", "--heartbeat-seconds", "1"],
            stdout=subprocess.DEVNULL, stderr=open(self.server_log, "w"))
        port = eventually("the server's port file", lambda: read(port_file).strip(), 20, 0.1)
        self.address = f"127.0.0.1:{port}"
        log(f"server on {self.address}, data in {data}")

    def client(self, *args):
        return run([self.client_bin, "--server", self.address, *args])

    def show(self, ident):
        return json.loads(self.client("show", ident, "--json"))

    def sbatch(self, *extra):
        env = dict(os.environ)
        env.update({
            "GRANULAR_SERVER": self.address,
            "GRANULAR_WORKER_BIN": self.worker_bin,
            "GRANULAR_IDLE_SECONDS": str(IDLE_SECONDS),
            # The workers' files go here, so the test sees the script remove them.
            "TMPDIR": os.path.join(self.dir, "node-tmp"),
        })
        os.makedirs(env["TMPDIR"], exist_ok=True)
        # One CPU and little memory each, so two fit a two-core node side by side; a time limit
        # that ends any worker this test might leave behind.
        out = subprocess.run(
            ["sbatch", "--parsable", "--job-name=granular-slurm-test", "--cpus-per-task=1",
             "--mem-per-cpu=500M", "--time=10", f"--chdir={self.dir}",
             f"--output={self.dir}/worker-%A_%a.log", *extra, SBATCH_SCRIPT],
            capture_output=True, text=True, env=env, timeout=60)
        check(out.returncode == 0, f"sbatch refused the job array: {out.stderr.strip()}")
        job = out.stdout.strip().split(";")[0]
        self.jobs.append(job)
        log(f"sbatch {' '.join(extra)}: job {job}")
        return job

    def tasks(self, job):
        """Array task id -> Slurm state, for the tasks of `job` still known to squeue."""
        out = run(["squeue", "-h", "-r", "-j", job, "-o", "%i %T"], check_rc=False)
        states = {}
        for line in out.splitlines():
            ident, _, state = line.partition(" ")
            if "_" in ident:
                states[ident.split("_", 1)[1]] = state.strip()
        return states

    def worker_log(self, job, task):
        return read(os.path.join(self.dir, f"worker-{job}_{task}.log"))

    # --- the test ---------------------------------------------------------------------------

    def run(self):
        self.start_server()
        job = self.sbatch("--array=0-1")
        eventually("both array tasks RUNNING",
                   lambda: list(self.tasks(job).values()) == ["RUNNING"] * 2, 60)
        registered = re.compile(r"worker (\S+) registered \(host")
        eventually("both workers registered",
                   lambda: len(registered.findall(read(self.server_log))) >= 2, 60)
        worker_ids = registered.findall(read(self.server_log))
        log(f"workers registered: {' '.join(worker_ids)}")
        for w in worker_ids:
            check(re.fullmatch(rf".+-{job}-[01]", w), f"worker id {w} does not name job {job}")

        study_file = os.path.join(self.dir, "study.json")
        with open(study_file, "w") as f:
            json.dump(STUDY, f)
        submitted = json.loads(self.client("submit", study_file, "--json"))
        study_id = submitted["study"]["id"]
        run_ids = [r["id"] for r in submitted["runs"]]
        check(len(run_ids) == 2, f"the study has {len(run_ids)} runs, not 2")
        log(f"submitted {study_id}: runs {' '.join(run_ids)}")

        # Each worker has one slot: both runs go out, one to each.
        def owners():
            runs = self.show(study_id)["runs"]
            o = {r["id"]: r["leaseOwner"] for r in runs if r["state"] == "RUN_STATE_RUNNING"}
            return o if len(set(o.values())) == 2 else None
        eventually("both runs RUNNING on different workers", owners, 60)

        # The first run into its shear, past a periodic checkpoint, is the one to interrupt.
        def victim():
            for r in self.show(study_id)["runs"]:
                if r["state"] == "RUN_STATE_RUNNING" and r["progressStrain"] >= CANCEL_AT_STRAIN:
                    return r
            return None
        victim_run = eventually(f"a run sheared to strain {CANCEL_AT_STRAIN}", victim, 120)
        run_id, owner = victim_run["id"], victim_run["leaseOwner"]
        task = owner.rsplit("-", 1)[1]
        other_task = "1" if task == "0" else "0"
        check(victim_run["progressStrain"] < STUDY["targetStrain"], "the run ended too soon")
        log(f"run {run_id} at strain {victim_run['progressStrain']:.3f} on {owner}: "
            f"scancel {job}_{task}")
        cancelled_at = time.monotonic()
        run(["scancel", f"{job}_{task}"])

        # The worker hands the run back: FailRun requeues it (the log says why) long before
        # its 120 s lease could run out.
        handed_back = re.compile(
            rf"run {run_id} failed on {re.escape(owner)}: worker {re.escape(owner)} stopped; "
            r"the run resumes from its checkpoint at strain ([0-9.]+) \(now QUEUED\)")
        m = eventually("the run handed back", lambda: handed_back.search(read(self.server_log)),
                       40)
        stopped_at = float(m.group(1))
        log(f"handed back at strain {stopped_at:.4f}, "
            f"{time.monotonic() - cancelled_at:.1f} s after scancel")
        check(CANCEL_AT_STRAIN <= stopped_at < STUDY["targetStrain"],
              f"handed back at strain {stopped_at}")
        eventually(f"task {job}_{task} gone from squeue", lambda: task not in self.tasks(job), 60)
        check(f"worker {owner} stopped" in self.worker_log(job, task),
              f"the cancelled worker's log does not say it stopped:\n{self.worker_log(job, task)}")
        log(f"task {job}_{task} ended {time.monotonic() - cancelled_at:.1f} s after scancel")

        # Its run is resumed by the other worker when that one is done with its own run. Should
        # that worker have left already (it found nothing to do), a new one is sbatch'ed.
        resumer_job, resumer_task = job, other_task
        if other_task not in self.tasks(job):
            resumer_job = self.sbatch("--array=0")
            resumer_task = "0"
        def ended():
            s = self.show(study_id)
            return s if s["study"]["state"] not in ("RUN_STATE_QUEUED", "RUN_STATE_RUNNING") else None
        rec = eventually("the study to end", ended, 180, 1)
        states = {r["id"]: r["state"] for r in rec["runs"]}
        check(rec["study"]["state"] == "RUN_STATE_SUCCEEDED" and
              set(states.values()) == {"RUN_STATE_SUCCEEDED"}, f"the study ended as {states}")
        log(f"study {study_id} SUCCEEDED ({time.monotonic() - started:.0f} s since the start)")
        resumed = self.show(run_id)["run"]
        check(resumed["attempts"] == 2, f"run {run_id} took {resumed['attempts']} attempts, not 2")

        # The resuming worker took up the checkpoint the stopped one left, not a fresh sample.
        name = resumed["name"]
        line = re.compile(rf"run {run_id} \({re.escape(name)}\): resumed at strain ([0-9.]+)")
        m = eventually("the resuming worker's log",
                       lambda: line.search(self.worker_log(resumer_job, resumer_task)), 20)
        check(abs(float(m.group(1)) - stopped_at) < 1e-3,
              f"resumed at strain {m.group(1)}, stopped at {stopped_at}")
        check(f"run {run_id} ({name}): compressed" not in self.worker_log(resumer_job, resumer_task),
              "the resuming worker compressed the run again")
        log(f"resumed by {resumer_job}_{resumer_task} at strain {float(m.group(1)):.4f}")

        # Nothing left to do: the last worker leaves by itself and the script removes its files.
        eventually(f"{resumer_job}_{resumer_task} leaving when idle",
                   lambda: resumer_task not in self.tasks(resumer_job), IDLE_SECONDS + 60)
        check(f"idle for {IDLE_SECONDS} s, leaving" in self.worker_log(resumer_job, resumer_task),
              "the last worker did not leave for being idle")
        left = os.listdir(os.path.join(self.dir, "node-tmp"))
        check(not left, f"the workers' files were not removed: {left}")
        log("the last worker left when idle; its files are gone")

    def clean_up(self, failed):
        for job in self.jobs:
            subprocess.run(["scancel", job], capture_output=True, timeout=30)
        if self.server is not None:
            self.server.terminate()
            try:
                self.server.wait(10)
            except subprocess.TimeoutExpired:
                self.server.kill()
                self.server.wait()
        # A cancelled worker may still be writing its log for up to Slurm's KillWait.
        for job in self.jobs:
            try:
                eventually(f"job {job} gone", lambda: not self.tasks(job), 40, deadline=False)
            except Failure as e:
                log(str(e))
        if failed:
            for name in sorted(os.listdir(self.dir)):
                if name.endswith(".log"):
                    print(f"----- {name}\n{read(os.path.join(self.dir, name))[-6000:]}")
        if os.environ.get("GRANULAR_SLURM_KEEP") == "1" or failed:
            log(f"kept {self.dir}")
        else:
            shutil.rmtree(self.dir, ignore_errors=True)


def main():
    state = cluster_answers()
    if state is None:
        print("SKIPPED: no Slurm cluster answers sinfo; run deploy/slurm/setup-local-cluster.sh")
        return SKIP
    log(f"Slurm answers: node {state}")

    # A SIGTERM or Ctrl-C still cancels the jobs and stops the server.
    def stop(signum, _frame):
        raise Failure(f"stopped by signal {signum}")
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGHUP, stop)

    test = None
    failed = True
    try:
        test = Test()
        test.run()
        failed = False
    except (Failure, KeyboardInterrupt, subprocess.TimeoutExpired) as e:
        print(f"FAILED: {e}", flush=True)
    finally:
        if test is not None:
            test.clean_up(failed)
    if failed:
        return 1
    log("PASSED")
    return 0


if __name__ == "__main__":
    sys.exit(main())
