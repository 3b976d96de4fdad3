"""The executive: frame tasks, the beside rate group (slot, uptake, misses), faults, timing books."""

import threading

import pytest

from flightsw.executive import CoreFault, Executive, InlineRunner, TaskSpec, ThreadRunner


class Counter:
    """A frame task that counts its runs and can be told to raise."""

    def __init__(self, fail_on=()):
        self.runs, self.recovered, self.fail_on = 0, [], set(fail_on)

    def run(self):
        self.runs += 1
        if self.runs in self.fail_on:
            raise ValueError(f"run {self.runs}")

    def recover(self, error):
        self.recovered.append(str(error))


class Doubler:
    """A beside task: its job doubles the frame index it was started on; ``adopted`` records uptakes."""

    def __init__(self, gate=None, fail_job_on=(), nan_on=()):
        self.frame = 0
        self.adopted, self.recovered = [], []
        self.gate, self.fail_job_on, self.nan_on = gate, set(fail_job_on), set(nan_on)

    def start(self):
        k, gate, fail = self.frame, self.gate, self.frame in self.fail_job_on

        def job():
            if gate is not None:
                gate.wait(5.0)
            if fail:
                raise RuntimeError(f"job of frame {k}")
            return (k, 2 * k)

        return job

    def adopt(self, result):
        if result[0] in self.nan_on:
            raise CoreFault(f"non-finite output of frame {result[0]}")
        self.adopted.append(result)

    def recover(self, error):
        self.recovered.append(str(error))


def table():
    return (TaskSpec("fast", 1, 1.0), TaskSpec("slow", 10, 20.0, beside=True), TaskSpec("last", 1, 1.0))


def fly(ex, beside, frames):
    for k in range(frames):
        beside.frame = k
        ex.run_frame(k)


def test_frame_tasks_run_on_their_divider_and_a_raising_task_is_a_counted_fault():
    fast, last, slow = Counter(fail_on={3, 7}), Counter(), Doubler()
    ex = Executive(table(), {"fast": fast, "slow": slow, "last": last}, frame_budget_ms=40.0)
    fly(ex, slow, 20)
    assert (fast.runs, last.runs) == (20, 20)  # the frame went on after each fault
    assert fast.recovered == ["run 3", "run 7"]
    assert ex.books["fast"].faults == 2 and ex.faults == 2
    assert ex.books["fast"].last_fault == "ValueError: run 7"
    assert ex.books["fast"].timing.count == 20


def test_a_beside_task_is_taken_up_at_its_next_slot_with_the_inputs_of_its_start():
    slow = Doubler()
    ex = Executive(table(), {"fast": Counter(), "slow": slow, "last": Counter()}, frame_budget_ms=40.0)
    fly(ex, slow, 9)
    assert slow.adopted == []  # started at frame 0, not yet taken up
    fly_from = 9
    for k in range(fly_from, 31):
        slow.frame = k
        ex.run_frame(k)
        if k == 10:
            assert slow.adopted == [(0, 0)]
    assert slow.adopted == [(0, 0), (10, 20), (20, 40)]
    assert ex.books["slow"].timing.count == 3 and ex.books["slow"].slot_misses == 0


def test_thread_and_inline_runners_give_the_same_uptakes_in_lockstep():
    results = []
    for runner in (InlineRunner(), ThreadRunner()):
        slow = Doubler()
        ex = Executive(table(), {"fast": Counter(), "slow": slow, "last": Counter()}, frame_budget_ms=40.0,
                       runner=runner, wait_for_beside=True)
        fly(ex, slow, 95)
        runner.close()
        results.append(slow.adopted)
    assert results[0] == results[1] and len(results[0]) == 9


def test_in_real_time_a_late_cycle_is_a_slot_miss_and_is_taken_up_when_ready():
    gate = threading.Event()
    slow = Doubler(gate=gate)
    runner = ThreadRunner()
    ex = Executive(table(), {"fast": Counter(), "slow": slow, "last": Counter()}, frame_budget_ms=40.0,
                   runner=runner, wait_for_beside=False)
    fly(ex, slow, 21)  # the job of frame 0 is held: slots 10 and 20 miss, nothing new starts
    assert slow.adopted == [] and ex.books["slow"].slot_misses == 2
    gate.set()
    ex.drain()
    for k in range(21, 40):
        slow.frame = k
        ex.run_frame(k)
    assert slow.adopted == [(0, 0)]  # the late result is taken up at slot 30, the next one starts there
    ex.drain()
    slow.frame = 40
    ex.run_frame(40)
    assert slow.adopted == [(0, 0), (30, 60)]
    runner.close()


def test_a_raising_job_or_a_refused_output_is_a_fault_and_the_output_in_force_stays():
    slow = Doubler(fail_job_on={10}, nan_on={20})
    ex = Executive(table(), {"fast": Counter(), "slow": slow, "last": Counter()}, frame_budget_ms=40.0)
    fly(ex, slow, 41)
    assert slow.adopted == [(0, 0), (30, 60)]
    assert slow.recovered == ["job of frame 10", "non-finite output of frame 20"]
    assert ex.books["slow"].faults == 2


def test_frame_books_split_late_starts_from_over_budget_frames():
    ex = Executive(table(), {"fast": Counter(), "slow": Doubler(), "last": Counter()}, frame_budget_ms=40.0)
    ex.record_frame(1.0)
    ex.record_frame(45.0)                        # ran long: our code
    ex.record_frame(45.0, missed_deadline=True)  # ran long and missed: still our code
    ex.record_frame(2.0, missed_deadline=True)   # within budget but missed: woke late
    ex.record_frame(60.0, missed_deadline=True, host_stopped_ms=58.0)  # long only while the machine stopped
    ex.record_frame(70.0, host_stopped_ms=5.0)   # long by our own 65 ms: ours, whatever else happened
    stats = ex.stats()
    assert (stats.count, stats.over_budget, stats.late_start, stats.host_paused, stats.overruns) == (6, 3, 1, 1, 5)
    assert stats.max_ms == 70.0 and stats.p50_ms == pytest.approx(45.0, rel=0.01)
    report = ex.report()
    assert report["frames"]["late_start"] == 1 and set(report["tasks"]) == {"fast", "slow", "last"}


def test_a_table_naming_a_task_without_a_function_is_refused():
    with pytest.raises(ValueError, match="without a function.*slow"):
        Executive(table(), {"fast": Counter(), "last": Counter()}, frame_budget_ms=40.0)


def test_the_host_watch_sees_the_machine_stop_and_only_inside_the_window():
    import os
    import signal
    import time

    from flightsw.hostwatch import HostWatch

    watch = HostWatch()
    try:
        time.sleep(0.3)  # the watch is up and ticking
        before = time.monotonic()
        os.kill(watch._proc.pid, signal.SIGSTOP)  # to the watch, this is the machine stopping
        time.sleep(0.12)
        os.kill(watch._proc.pid, signal.SIGCONT)
        time.sleep(0.05)
        after = time.monotonic()
        assert watch.stopped_s(before, after) == pytest.approx(0.12, abs=0.03)
        assert watch.stopped_s(after, after + 1.0) == 0.0
        assert watch.stopped_s(before, before + 0.06) == pytest.approx(0.06, abs=0.02)  # the overlap only
    finally:
        watch.close()
    assert watch._proc.poll() is not None  # stopped by close()


def test_io_tasks_are_run_by_the_app_after_the_cores_and_booked():
    ran = []
    core = Counter()
    tasks = (TaskSpec("core", divider=1, budget_ms=1.0), TaskSpec("tlm", divider=5, budget_ms=1.0, io=True),
             TaskSpec("hb", divider=25, budget_ms=1.0, io=True))
    ex = Executive(tasks, {"core": core}, frame_budget_ms=40.0)   # no function for the I/O rows: allowed
    for k in range(50):
        ex.run_frame(k)
        ran.append(("frame", core.runs))
        ex.run_io(k, {"tlm": lambda: ran.append(("tlm", core.runs))})   # the app gives what it has links for
    assert core.runs == 50 and [r for r in ran if r[0] == "tlm"] == [("tlm", k + 1) for k in range(0, 50, 5)]
    assert ex.books["tlm"].timing.count == 10 and ex.books["hb"].timing.count == 0
    with pytest.raises(ValueError, match="without a function"):
        Executive((TaskSpec("core", divider=1, budget_ms=1.0),), {}, frame_budget_ms=40.0)
