"""A process beside a node for work of seconds of CPU (the first-mode identification), so that
the node's callbacks never wait for it: not on its executor (one thread) and not for the GIL,
which a thread of the same process would hold for its Python parts (up to the 5 ms switch
interval at a time, against a deck callback of 0.2 ms).

The process is started at the first job (an absent measured topic costs nothing), ``spawn``
(no fork of a process with DDS threads), at the lowest priority (Linux ``SCHED_IDLE``, else
nice 19: it runs on CPU time nothing else wants, so on a busy machine the node and its
neighbours come first and an identification takes longer), BLAS on one thread, SIGINT ignored (a Ctrl-C to the process group is
the node's to handle); it ends with the node (:meth:`Worker.close`), or by itself when the
node's end of the pipe closes (the node killed).
"""
import multiprocessing
import os
import signal
import threading


def _serve(jobs, results):
    """The worker process: run each ``(function, args)`` received, send back ``(True,
    result)`` or ``(False, 'Error: text')``, until the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # Linux: run only on CPU time nothing else wants
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except (AttributeError, OSError):
        try:
            os.nice(19)
        except OSError:
            pass
    from threadpoolctl import threadpool_limits
    threadpool_limits(limits=1)
    while True:
        try:
            function, args = jobs.recv()
        except (EOFError, OSError):
            return
        try:
            outcome = (True, function(*args))
        except Exception as exc:  # noqa: BLE001 (reported to the node, which goes on)
            outcome = (False, f'{type(exc).__name__}: {exc}')
        results.send(outcome)


class Worker:
    """One job at a time in a process of its own; :meth:`submit` and :meth:`poll` never
    block the caller (the job is pickled and sent from a thread of its own)."""

    def __init__(self):
        self._process = None
        self._jobs = self._results = None
        self.busy = False
        """A job has been submitted and its outcome not yet taken by :meth:`poll`."""

    def _start(self):
        context = multiprocessing.get_context('spawn')
        child_jobs, self._jobs = context.Pipe(duplex=False)
        self._results, child_results = context.Pipe(duplex=False)
        self._process = context.Process(target=_serve, args=(child_jobs, child_results),
                                        name='g25-identification', daemon=True)
        self._process.start()
        child_jobs.close()
        child_results.close()

    def submit(self, function, *args):
        """Run ``function(*args)`` in the worker process (started if need be)."""
        if self.busy:
            raise RuntimeError('the worker is busy')
        if self._process is None or not self._process.is_alive():
            self.close()
            self._start()
        self.busy = True
        jobs = self._jobs
        threading.Thread(target=self._send, args=(jobs, (function, args)), daemon=True,
                         name='g25-identification-send').start()

    @staticmethod
    def _send(jobs, job):
        try:
            jobs.send(job)
        except (OSError, ValueError):
            pass  # the process ended: poll() says so

    def poll(self):
        """The outcome of the job submitted, ``(True, result)`` or ``(False, why)``, once it
        is done; None while it runs or when there is none."""
        if not self.busy:
            return None
        try:
            if self._results.poll():
                self.busy = False
                return self._results.recv()
        except (EOFError, OSError):
            pass
        if not self._process.is_alive():
            self.busy = False
            return False, f'the worker process ended (exit status {self._process.exitcode})'
        return None

    def close(self):
        """End the worker process (a job in progress is abandoned)."""
        if self._process is not None:
            for end in (self._jobs, self._results):
                end.close()
            if self._process.is_alive():
                self._process.terminate()
            self._process.join(2.0)
            self._process = None
        self.busy = False
