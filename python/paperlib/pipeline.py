"""Executing the runs: the skip rules (decide), the oscillon processes at most -j at a time, the
--budget planner and --fill, each run's digest when its process ends, and a stopped run's
directory packed into results/ (resume.tar.xz) so that another machine continues it."""
from __future__ import annotations

import ctypes
import datetime
import json
import os
import shlex
import shutil
import signal
import subprocess
import time
import traceback
from typing import Dict, List, Optional, Sequence, Tuple

from .common import ROOT, finite, log
from .digest import make_digest
from .results import DIGEST_JSON, FINAL_STATE_SUFFIX, FINAL_STATE_XZ, RESUME_XZ, is_stored, read_digest, read_json, remove_stored, sha256_of, store_final_state, store_run_dir, unpack_final_state, unpack_run_dir, write_digest_files, write_json_atomic
from .runs import ESTIMATED_WALL_S, Run


DIGEST_REFRESH_S = 600  # a running run's digest is rewritten at most this often

# The planner's estimate for a run begun on this machine: at its own pace, where that is slower than
# the table's, once this fraction of its cycles is done (Pipeline.estimate).
PACE_AFTER = 0.2

# --fill: no filler is started in the last minutes of the budget (a 181,390-grain run needs about
# one to load its state and a cycle, 70 s, before it can stop at a cycle boundary).
FILL_MIN_S = 300.0

def _pdeathsig() -> None:
    """In the child: SIGTERM when the pipeline dies (even by SIGKILL), so that no oscillon is
    left running unattended in a run directory that the next pipeline would resume."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_state(d: str) -> str:
    """absent | fresh (a directory to start with --force) | running | stopped | finished |
    failed."""
    if not os.path.isdir(d) or not os.path.exists(os.path.join(d, "config.toml")):
        return "absent"
    st = read_json(os.path.join(d, "status.json")).get("state", "")
    if st in ("finished", "failed"):
        return st
    if not os.path.exists(os.path.join(d, "checkpoint.bin")):
        return "fresh"  # killed before its first checkpoint: nothing to resume
    return st if st in ("running", "stopped") else "stopped"


def decide(r: Run, digest: Optional[dict], dir_state: str) -> Tuple[str, str]:
    """What to do with run r, from its digest and the state of its run directory (run_state):
    ("resume", "")      a run directory to continue;
    ("finished", note)  skip it; the note (logged) when its definition has changed since;
    ("failed", error)   skip it and report it (a failed run would fail again);
    ("run", "")         start it: no run directory (a stopped or running digest from another
                        machine is replaced by the new run's own), or ("run-force", "") over a
                        directory killed before its first checkpoint."""
    if dir_state in ("running", "stopped"):
        return "resume", ""
    state = dir_state if dir_state in ("finished", "failed") else (digest or {}).get("state")
    if state == "finished":
        if digest and digest.get("definition") != r.definition():
            return "finished", (f"finished, but its definition changed since (was "
                                f"{json.dumps(digest.get('definition'))}, now "
                                f"{json.dumps(r.definition())}; --redo {r.name} runs it again)")
        return "finished", ""
    if state == "failed":
        return "failed", (digest or {}).get("error", "")
    return ("run-force" if dir_state == "fresh" else "run"), ""


def in_parts(rec: dict) -> str:
    """", in 3 parts" for an archive stored split (results.PART_BYTES), else ""."""
    n = rec.get("parts", 1)
    return f", in {n} parts" if n > 1 else ""


def last_error_line(path: str) -> str:
    try:
        with open(path, errors="replace") as fh:
            lines = [ln.strip() for ln in fh if ln.strip()]
    except OSError:
        return ""
    for ln in reversed(lines):
        if "error" in ln.lower():
            return ln[:400]
    return lines[-1][:400] if lines else ""


class Pipeline:
    # The final states that runs start from are committed with results/ (and taken out of the
    # tree once every run starting from them has finished); the maps keep theirs out (.gitignore).
    final_states_committed = True

    def __init__(self, mode: str, runs: List[Run], out: str, results: str, binary: str, jobs: int,
                 budget_s: Optional[float] = None, fill: bool = False, pack_stopped: bool = True):
        self.mode, self.runs, self.out, self.binary, self.jobs = mode, runs, out, binary, jobs
        # A stopped run's directory is packed into results/ (resume.tar.xz) when its digest is
        # written; not by --no-run, which may run beside a pipeline that resumes the run.
        self.pack_stopped = pack_stopped
        # --budget: no run is started that would not end before this instant (time.monotonic)
        self.deadline = None if budget_s is None else time.monotonic() + budget_s
        # --fill: a core that nothing fitting the budget can use runs one of the runs that do
        # not fit ("fillers"), stopped (resumable) at the deadline or when a fitting run needs
        # its core: on a machine that is kept, the next invocation continues it.
        self.fill = fill and self.deadline is not None
        self.fillers: Dict[str, bool] = {}  # running fillers -> signalled to stop
        self.results = results
        self.by_name = {r.name: r for r in runs}
        self.dependents = {r.start_from for r in runs if r.start_from}  # runs others start from
        self.timings_path = os.path.join(out, "timings.json")
        self.timings = read_json(self.timings_path)
        self.outcome: Dict[str, str] = {}   # name -> finished | failed | blocked | error | stopped
        self.messages: Dict[str, str] = {}
        self.stop = 0                       # signals received
        self.running: Dict[str, Tuple[subprocess.Popen, float, str, object]] = {}
        self.started = 0                    # oscillon processes started by this invocation
        self.digest_at: Dict[str, float] = {}  # when a running run's digest was last written

    def dir(self, r: Run) -> str:
        return os.path.join(self.out, r.name)

    # --- the budget planner ---------------------------------------------------------------------
    def estimate(self, r: Run) -> float:
        """Seconds of wall time r still needs: its finished digest's own wall time where an
        earlier run of the same definition left one, else ESTIMATED_WALL_S (0 if unknown: the
        quick mode's runs). A run directory to resume needs the fraction of cycles not done, or,
        once PACE_AFTER of them are, more if its own pace so far (wall_s per cycle of its
        status) says so; never less: a layer's first cycles are often its cheapest (fig3-squares:
        41 s per cycle over the first 29, 81 over the rest), and a run that overruns the session
        is lost where one deferred still fills a core (--fill)."""
        dg = self.digest(r.name) or {}
        full = self.estimated_wall_s(r)
        if dg.get("state") == "finished" and finite(dg.get("wall_s")) and \
                dg.get("definition") == r.definition():
            full = float(dg["wall_s"])
        st = read_json(os.path.join(self.dir(r), "status.json"))
        total = dg.get("cycles") or 0
        if run_state(self.dir(r)) in ("running", "stopped") and total > 0:
            done = min(float(st.get("cycle", 0)), total)
            left = full * (1.0 - done / total)
            if done >= PACE_AFTER * total and finite(st.get("wall_s")) and st["wall_s"] > 0:
                left = max(float(st["wall_s"]) / done * (total - done), left)
            return left
        return full

    def estimated_wall_s(self, r: Run) -> float:
        """The table's estimate for r before any run of it: ESTIMATED_WALL_S in full mode (0,
        unknown, in quick mode). A pipeline of other runs (python/mapslib) gives its own."""
        return ESTIMATED_WALL_S.get(r.name, 0.0) if self.mode == "full" else 0.0

    def fits(self, r: Run) -> Tuple[bool, str]:
        """Whether r, started now, ends within the budget (with a 15% margin for a noisy host)."""
        if self.deadline is None:
            return True, ""
        need, left = 1.15 * self.estimate(r), self.deadline - time.monotonic()
        return need <= left, f"needs ~{need / 60:.0f} min, {max(left, 0) / 60:.0f} min of the budget left"

    def digest(self, name: str) -> Optional[dict]:
        return read_digest(self.results, name)

    # --- digests and final states -------------------------------------------------------------
    def write_digest(self, r: Run, error: str = "") -> Optional[dict]:
        """(Re)writes r's digest from its run directory; for a finished run that others start
        from, also stores its final state. Returns the digest (None if it could not be made)."""
        d = self.dir(r)
        try:
            doc, arrays = self.make_digest(r, d)
            if doc["wall_s"] is None:  # no wall time in status.json: the pipeline's timings
                tim = self.timings.get(r.name, {}).get("sessions", [])
                doc["wall_s"] = sum(s["wall_s"] for s in tim) if tim else None
            if doc["state"] == "failed" or error:
                doc["error"] = (error or last_error_line(os.path.join(self.out, "logs", r.name + ".log"))
                                or last_error_line(os.path.join(d, "log.txt")))
            if r.name in self.dependents and doc["state"] == "finished":
                doc["final_state"] = self.keep_final_state(r)
            resume = self.keep_packed_run(r, doc["state"])
            if resume:
                doc["resume"] = resume
            write_digest_files(self.results, r.name, doc, arrays)
            if not resume:
                self.drop_packed_run(r)
        except Exception as exc:  # a damaged run directory must not stop the pipeline: report
            traceback.print_exc()
            log(f"note   {r.name}: cannot write its digest ({exc})")
            return None
        return doc

    def make_digest(self, r: Run, d: str) -> Tuple[dict, Dict[str, "object"]]:
        """r's run directory d -> digest.json's content and digest.h5's arrays (digest.py)."""
        return make_digest(r, d, self.mode)

    def keep_final_state(self, r: Run) -> dict:
        """The record of r's final state in results/ (digest.json "final_state"), compressed from
        its checkpoint.bin unless the stored one already is that checkpoint."""
        ck = os.path.join(self.dir(r), "checkpoint.bin")
        xz = os.path.join(self.results, r.name, FINAL_STATE_XZ)
        old = (self.digest(r.name) or {}).get("final_state")
        if old and is_stored(xz) and old.get("sha256") == sha256_of(ck):
            return old
        rec = store_final_state(ck, xz)
        log(f"store  {r.name}: final state ({rec['bytes'] / 1e6:.1f} MB) -> {xz} "
            f"({rec['xz_bytes'] / 1e6:.1f} MB{in_parts(rec)})")
        return rec

    def keep_packed_run(self, r: Run, state: str) -> Optional[dict]:
        """The record of r's packed run directory (digest.json "resume") while r is not finished:
        packed afresh from a stopped directory that no process of this pipeline is running (unless
        the stored archive already holds its checkpoint), else the stored one, an earlier restart
        point that still continues the same trajectory. None for a finished or failed run."""
        if state in ("finished", "failed"):
            return None
        xz = os.path.join(self.results, r.name, RESUME_XZ)
        old = (self.digest(r.name) or {}).get("resume")
        old = old if old and is_stored(xz) else None
        d = self.dir(r)
        if not (self.pack_stopped and r.name not in self.running and run_state(d) == "stopped"):
            return old
        if old and old.get("checkpoint_sha256") == sha256_of(os.path.join(d, "checkpoint.bin")):
            return old
        rec = store_run_dir(d, xz)
        log(f"pack   {r.name}: its run directory at cycle {rec['cycle']} ({rec['bytes'] / 1e6:.1f} MB) "
            f"-> {xz} ({rec['xz_bytes'] / 1e6:.1f} MB{in_parts(rec)}): another machine continues it from there")
        return rec

    def drop_packed_run(self, r: Run) -> None:
        xz = os.path.join(self.results, r.name, RESUME_XZ)
        if is_stored(xz):
            remove_stored(xz)
            log(f"note   {r.name}: {xz} removed (the run has ended)")

    def restore(self, r: Run) -> None:
        """A run with no run directory here whose digest holds a packed one of the same
        definition: the directory is unpacked (checkpoint verified), and the run resumes from it.
        A damaged archive is reported, and the run starts afresh."""
        dg = self.digest(r.name) or {}
        rec = dg.get("resume")
        if not rec or run_state(self.dir(r)) not in ("absent", "fresh") or \
                dg.get("state") in ("finished", "failed"):
            return
        xz = os.path.join(self.results, r.name, RESUME_XZ)
        if dg.get("definition") != r.definition():
            log(f"note   {r.name}: {xz} is of an earlier definition: not resumed")
            return
        if os.path.isdir(self.dir(r)):  # a directory killed before its first checkpoint
            shutil.rmtree(self.dir(r))
        try:
            unpack_run_dir(xz, self.dir(r), rec.get("checkpoint_sha256", ""))
        except ValueError as exc:
            log(f"note   {r.name}: cannot continue from {xz} ({exc}); it starts afresh")
            return
        log(f"unpack {r.name}: its run directory at cycle {rec.get('cycle')} from {xz} "
            f"(checkpoint sha256 checked): resumed from there")

    def refresh_digests(self) -> None:
        """At start: a digest for every run directory whose digest is missing or older than its
        status.json, or whose final state others start from is not stored yet."""
        for r in self.runs:
            d = self.dir(r)
            status = os.path.join(d, "status.json")
            if not (os.path.exists(status) and os.path.exists(os.path.join(d, "config.json"))):
                continue
            dj = os.path.join(self.results, r.name, DIGEST_JSON)
            stale = not os.path.exists(dj) or os.path.getmtime(dj) < os.path.getmtime(status)
            state = run_state(d)
            unstored = (r.name in self.dependents and state == "finished"
                        and not is_stored(os.path.join(self.results, r.name, FINAL_STATE_XZ)))
            if stale or unstored:
                log(f"digest {r.name}: from its run directory ({state})")
                self.write_digest(r)

    def refresh_running(self) -> None:
        """The digest of a running run from its checkpointed results: at most every
        and only when a checkpoint came since the last one."""
        now = time.monotonic()
        for name in self.running:
            if now - self.digest_at.get(name, now) < DIGEST_REFRESH_S:
                continue
            self.digest_at[name] = now
            d = self.dir(self.by_name[name])
            status = os.path.join(d, "status.json")
            dj = os.path.join(self.results, name, DIGEST_JSON)
            if not os.path.exists(os.path.join(d, "checkpoint.bin")):
                continue  # before its first checkpoint: results.h5 is open for writing, nothing to read
            if os.path.exists(status) and (not os.path.exists(dj)
                                           or os.path.getmtime(dj) < os.path.getmtime(status)):
                self.write_digest(self.by_name[name])

    def initial_state(self, r: Run, waiting: set) -> Tuple[Optional[str], str]:
        """The path of the state r starts from, and "": the checkpoint of its run directory, or
        else the final state stored in results/, unpacked and verified. (None, "wait") while that
        run is still to run in this invocation; (None, why) when r cannot start."""
        dep = r.start_from
        if dep in waiting:
            return None, "wait"
        dep_dir = self.dir(self.by_name[dep])
        ck = os.path.join(dep_dir, "checkpoint.bin")
        if run_state(dep_dir) == "finished" and os.path.exists(ck):
            return ck, ""
        dd = self.digest(dep) or {}
        if dd.get("state") != "finished":
            return None, f"its initial state {dep} did not finish ({dd.get('state', 'not run')})"
        rec = dd.get("final_state") or {}
        xz = os.path.join(self.results, dep, FINAL_STATE_XZ)
        if not rec.get("sha256") or not is_stored(xz):
            rel = os.path.relpath(xz, ROOT)
            again = (f"--redo {dep},{r.name} runs both again: a run is reproducible from its seed, "
                     f"so {dep} ends in the same state with the same engine")
            if self.final_states_committed:
                again = (f"a final state is taken out of the tree once every run starting from it "
                         f"has finished: `git log --diff-filter=D -- {rel}` names the commit that "
                         f"removed it, and `git checkout <that commit>~1 -- {rel}` brings it back; or "
                         + again)
            return None, f"its initial state {dep} finished, but neither {dep_dir} nor {xz} is here ({again})"
        try:
            path = unpack_final_state(xz, os.path.join(self.out, dep + FINAL_STATE_SUFFIX),
                                      rec["sha256"])
        except ValueError as exc:
            return None, f"its initial state {dep}: {exc}"
        log(f"state  {r.name}: starts from {path} (unpacked from {xz}, sha256 checked)")
        return path, ""

    # --- processes ----------------------------------------------------------------------------
    def _signal(self, signum, _frame) -> None:
        self.stop += 1
        # First signal: one SIGTERM each (checkpoint at the next cycle boundary, exit 3).
        # A second one: SIGINT again, and oscillon exits at once (resumable from its last
        # checkpoint), as a second Ctrl-C does to oscillon itself.
        sig = signal.SIGTERM if self.stop == 1 else signal.SIGINT
        if self.stop == 1:
            log(f"signal {signum}: stopping the running oscillon processes at their next cycle "
                f"boundary (a second signal stops them at once)")
        for name, (p, *_rest) in self.running.items():
            if p.poll() is None:
                try:
                    p.send_signal(sig)
                except ProcessLookupError:
                    pass

    def command(self, r: Run, action: str, initial_state: Optional[str]) -> Tuple[List[str], str]:
        """The oscillon command line that runs r (action: run, run-force, resume), and its kind
        ("run" or "resume") for timings.json and the log."""
        d = self.dir(r)
        if action == "resume":
            cmd, kind = [self.binary, "resume", d, "-q"], "resume"
        else:  # the run file relative to the repository (the cwd): metadata.json records it so
            cmd = [self.binary, "run", r.file, "-o", d, "-q"]
            if action == "run-force":
                cmd.append("--force")
            for s in r.all_sets(initial_state):
                cmd += ["--set", s]
            kind = "run"
        return cmd, kind

    def launch(self, r: Run, action: str, initial_state: Optional[str] = None) -> None:
        d = self.dir(r)
        cmd, kind = self.command(r, action, initial_state)
        os.makedirs(os.path.join(self.out, "logs"), exist_ok=True)
        fh = open(os.path.join(self.out, "logs", r.name + ".log"), "a")
        fh.write(f"\n### {datetime.datetime.now().isoformat(timespec='seconds')}  "
                 f"{' '.join(shlex.quote(c) for c in cmd)}\n")
        fh.flush()
        self.timings.setdefault(r.name, {"sessions": []})
        log(f"{kind:6s} {r.name}" + (f" (was {run_state(d)})" if kind == "resume" else "") + ": " +
            " ".join(shlex.quote(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c)
                     for c in cmd[1:]))
        p = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT,
                             preexec_fn=_pdeathsig, start_new_session=True)
        self.running[r.name] = (p, time.monotonic(), kind, fh)
        self.digest_at[r.name] = time.monotonic()
        self.started += 1

    def progress(self, name: str) -> str:
        """A running run's last checkpoint (cycle of all) and when it should end (estimate)."""
        st = read_json(os.path.join(self.dir(self.by_name[name]), "status.json"))
        total = (self.digest(name) or {}).get("cycles")
        left = self.estimate(self.by_name[name])
        end = (datetime.datetime.now() + datetime.timedelta(seconds=left)).strftime("%H:%M")
        return (f"{name} (checkpoint at cycle {st.get('cycle', '?')}" +
                (f" of {total}" if total else "") + (f", ends ~{end}" if left > 0 else "") + ")")

    # --- --fill ---------------------------------------------------------------------------------
    def preemptible(self) -> bool:
        return any(not sent for sent in self.fillers.values())

    def stop_filler(self, name: str, why: str) -> None:
        """SIGTERM to a filler: it checkpoints at its next cycle boundary and exits, resumable."""
        self._stop(name, f"a filler (--fill), stopped at its next cycle boundary: {why}",
                   f"a filler (--fill), stopped: {why}")

    def stop_overrun(self, name: str) -> None:
        """--fill, at the budget's end: a run started because its estimate fitted, still running,
        is stopped like a filler (and packed) rather than lost with the session."""
        self._stop(name, "still running at the budget's end (its estimate was short): stopped at "
                         "its next cycle boundary (--fill)",
                   "stopped at the budget's end (--fill), having overrun its estimate")

    def _stop(self, name: str, line: str, why: str) -> None:
        self.fillers[name] = True
        log(f"stop   {name}: {line}")
        self.messages[name] = (f"{why}; resumable from its run directory (packed in results/ as "
                               f"{RESUME_XZ} for another machine)")
        p = self.running[name][0]
        if p.poll() is None:
            try:
                p.send_signal(signal.SIGTERM)
            except ProcessLookupError:
                pass

    def fill_free_cores(self, spare: List[Run], waiting: set) -> None:
        """Starts fillers on the free cores: first a run this machine has already begun (its run
        directory resumes), then the shortest, each time the one with the least left to do: the
        likeliest to finish after all where its estimate errs on the long side (they do, by
        design). One whose initial state is not here is skipped. Not in the budget's last
        FILL_MIN_S."""
        while spare and len(self.running) < self.jobs and \
                self.deadline - time.monotonic() > FILL_MIN_S:
            spare.sort(key=lambda r: (run_state(self.dir(r)) not in ("running", "stopped"),
                                      self.estimate(r)))
            r = spare.pop(0)
            action, _ = decide(r, self.digest(r.name), run_state(self.dir(r)))
            if action not in ("run", "run-force", "resume"):
                continue
            init = None
            if r.start_from and action != "resume":
                init, why = self.initial_state(r, waiting)
                if init is None:
                    continue
            log(f"fill   {r.name}: a free core and nothing else fits the budget: started to be "
                f"stopped at its end (resumable: its run directory is packed into results/)")
            self.outcome[r.name] = "stopped"
            self.messages[r.name] = "a filler (--fill): started to be stopped at the budget's end"
            self.launch(r, action, init)
            self.fillers[r.name] = False

    def reap(self, name: str) -> None:
        """A process has ended: its timing, its outcome, and at once the run's digest."""
        p, t0, kind, fh = self.running.pop(name)
        wall = time.monotonic() - t0
        fh.close()
        rc = p.returncode
        rec = self.timings.setdefault(name, {"sessions": []})
        rec["sessions"].append({"kind": kind, "wall_s": round(wall, 3), "rc": rc,
                                "ended": datetime.datetime.now().isoformat(timespec="seconds")})
        write_json_atomic(self.timings_path, self.timings)
        state = run_state(self.dir(self.by_name[name]))
        if rc == 0 and state == "finished":
            self.outcome[name] = "finished"
            self.messages.pop(name, None)  # a filler that finished after all
            log(f"done   {name}: finished in {wall:.1f} s")
        elif rc == 3 or state == "stopped":
            self.outcome[name] = "stopped"
            log(f"stop   {name}: stopped after {wall:.1f} s (resumable)")
        elif rc in (130, -signal.SIGINT, -signal.SIGTERM) and self.stop:
            self.outcome[name] = "stopped"
            log(f"stop   {name}: interrupted after {wall:.1f} s (resumable from its last checkpoint)")
        else:
            self.outcome[name] = "failed" if state == "failed" else "error"
            msg = last_error_line(os.path.join(self.out, "logs", name + ".log"))
            self.messages[name] = msg
            log(f"FAIL   {name}: exit status {rc} after {wall:.1f} s: {msg}")
        if state != "absent":
            self.write_digest(self.by_name[name], error=self.messages.get(name, ""))

    def execute(self, selected: Sequence[str]) -> int:
        """Runs the runs named in `selected` (in the order of the mode's list); 0 when every one
        of them finished."""
        os.makedirs(self.out, exist_ok=True)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._signal)
        pending = [r for r in self.runs if r.name in selected]
        for r in pending:  # a run directory packed by another machine's pipeline
            self.restore(r)
        if self.deadline is not None:  # the runs begun on this machine first (their work here
            # counts only once they finish), then longest first: the cores stay busy to the end
            pending.sort(key=lambda r: (run_state(self.dir(r)) not in ("running", "stopped"),
                                        -self.estimate(r)))
        last_progress = time.monotonic()
        spare: List[Run] = []  # --fill: the runs that did not fit, to keep a free core busy
        while pending or self.running or (self.fill and spare and not self.stop and
                                          self.deadline - time.monotonic() > FILL_MIN_S):
            for r in list(pending):
                if self.stop or (len(self.running) >= self.jobs and not self.preemptible()):
                    break
                action, note = decide(r, self.digest(r.name), run_state(self.dir(r)))
                if action == "finished":
                    self.outcome[r.name] = "finished"
                    if note:
                        log(f"note   {r.name}: {note}")
                    pending.remove(r)
                    continue
                if action == "failed":
                    self.outcome[r.name] = "failed"
                    self.messages[r.name] = note
                    log(f"FAIL   {r.name}: failed in an earlier session (not retried; --redo "
                        f"{r.name} starts it afresh): {note}")
                    pending.remove(r)
                    continue
                init = None
                if r.start_from and action != "resume":
                    init, why = self.initial_state(r, {p.name for p in pending} | set(self.running))
                    if why == "wait":
                        continue
                    if init is None:
                        self.outcome[r.name] = "blocked"
                        self.messages[r.name] = why
                        log(f"skip   {r.name}: {why}")
                        pending.remove(r)
                        continue
                ok, why = self.fits(r)
                if not ok:  # the budget only shrinks: it will not fit later either
                    self.outcome[r.name] = "deferred"
                    self.messages[r.name] = f"not started: {why} (--budget)"
                    log(f"defer  {r.name}: {why}")
                    pending.remove(r)
                    if self.fill:
                        spare.append(r)
                    continue
                if len(self.running) >= self.jobs:  # a filler holds the core r needs
                    self.stop_filler(next(n for n, sent in self.fillers.items() if not sent),
                                     f"its core is needed by {r.name}")
                    break
                pending.remove(r)
                self.launch(r, action, init)
            if self.fill and not self.stop:
                self.fill_free_cores(spare, {p.name for p in pending} | set(self.running))
            if self.stop and not self.running:
                break
            for name in list(self.running):
                if self.running[name][0].poll() is not None:
                    self.reap(name)
                    if self.fillers.pop(name, None) is not None and self.fill and \
                            self.outcome.get(name) == "stopped" and self.deadline > time.monotonic():
                        spare.append(self.by_name[name])  # preempted: it may fill a core again
            if self.fill and time.monotonic() >= self.deadline:
                for name, sent in list(self.fillers.items()):
                    if not sent:
                        self.stop_filler(name, "the budget has ended")
                for name in list(self.running):  # started as fitting, but its estimate was short
                    if name not in self.fillers:
                        self.stop_overrun(name)
            self.refresh_running()
            if self.running and time.monotonic() - last_progress > 60:
                last_progress = time.monotonic()
                log("running: " + ", ".join(self.progress(name) for name in self.running))
            time.sleep(0.25)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_DFL)
        if self.stop:
            return 3
        return 0 if all(self.outcome.get(n) == "finished" for n in selected) else 1
