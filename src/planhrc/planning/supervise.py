"""The supervisor between planhrc and an external program, so that the program cannot outlive it.

planhrc starts this file (``python -I -S -B``, builtin modules only, so that it starts in a few
milliseconds) as a child, often ahead of need (a *spare*, ``planning.spare``). It arms
``PR_SET_PDEATHSIG`` and waits on its command descriptor for its one run: the program's argv,
working directory, environment (with the run's token), memory limit and cleanup directory. It
starts the program in a session of its own, under the memory limit, and waits. When planhrc dies,
even by SIGKILL, the kernel sends it SIGUSR1 and it kills the program's process group, every
process that carries the run's token in its environment (a planner that daemonised with
``setsid`` escapes the group, not its environment), and removes the run's temporary directory.
SIGTERM or SIGHUP (planhrc stopping the run, a closed terminal) kill the same processes but keep
the directory, which planhrc removes itself. (The kernel sends the death signal when the *thread*
that started the supervisor ends: planhrc gives a supervisor runs only from that thread, which
blocks until the run is over.) An end of file on the command descriptor before a command (planhrc
gone, or retiring an unused spare) ends the supervisor quietly.

Command: eight ASCII digits, the length of the body, then the body: NUL-separated fields ``MARKER
MEMORY_MB CLEANUP CWD N ARG1..ARGN KEY=VALUE...``, where MARKER is the token's environment entry
(``NAME=TOKEN``), also among the KEY=VALUE entries.

Protocol on the status descriptor: ``go`` once the command is read (planhrc may retry a run on a
fresh supervisor only before this line), ``pid N`` once the program runs (or ``error ERRNO TEXT``
when it cannot start, ``cwd ERRNO TEXT`` when the working directory cannot be entered), then
``rusage USER SYSTEM WALL PEAK_KB`` when it has ended (PEAK_KB: the largest address space seen,
``VmPeak`` read every few milliseconds while it ran, or its peak resident set if larger). The supervisor exits with the program's code, or
dies by the program's signal, so the caller sees what the program did.
"""

import _ctypes
import _thread
import posix
import resource
import sys
import time

TYPE_CHECKING = False  # typing costs milliseconds of the start; mypy knows the name
if TYPE_CHECKING:
    import signal as _signal
    from collections.abc import Callable
else:
    import _signal  # signal without its enum wrappers (6 ms to import)

PR_SET_PDEATHSIG = 1
PEAK_EVERY_S = 0.005  # how often the program's address space is read (VmPeak only grows)
HEADER = 8  # digits of the command's length
DEFAULT_PATH = b"/bin:/usr/bin"  # as os.get_exec_path without PATH
STOPS = (_signal.SIGUSR1, _signal.SIGTERM, _signal.SIGHUP)


class _Stop(Exception):
    """A stop request arrived (its signal number)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _Int(_ctypes._SimpleCData):  # type: ignore[type-arg]  # ctypes.c_int without the ctypes package (4 ms to import)
    _type_ = "i"


class _Function(_ctypes.CFuncPtr):  # a C function returning int, found in the process's libraries
    _flags_ = _ctypes.FUNCFLAG_CDECL
    _restype_ = _Int


class _Process:
    _handle = _ctypes.dlopen(None, 0)  # type: ignore[arg-type]  # the program and its libraries


def set_parent_death_signal(signum: int) -> bool:
    """Ask the kernel to send ``signum`` when our parent dies (Linux ``prctl``); False elsewhere."""
    try:
        prctl = _Function(("prctl", _Process()))  # type: ignore[arg-type]
        return int(prctl(PR_SET_PDEATHSIG, signum, 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def token_holders(marker: bytes) -> list[int]:
    """Processes (other than this one) whose environment carries the run's token (``NAME=TOKEN``)."""
    needle = b"\0" + marker + b"\0"
    me = posix.getpid()
    found = []
    try:
        entries = posix.listdir("/proc")
    except OSError:
        return []
    for entry in entries:
        if not entry.isdigit() or int(entry) == me:
            continue
        try:
            fd = posix.open(f"/proc/{entry}/environ", posix.O_RDONLY)
        except OSError:  # gone, or not ours
            continue
        try:
            chunks = []
            while chunk := posix.read(fd, 65536):
                chunks.append(chunk)
        except OSError:
            continue
        finally:
            posix.close(fd)
        if needle in b"\0" + b"".join(chunks) + b"\0":
            found.append(int(entry))
    return found


def _quietly(call: "Callable[..., object]", *args: object) -> None:
    """``call(*args)``, an OSError ignored (``contextlib.suppress`` costs 5 ms of the start)."""
    try:
        call(*args)
    except OSError:
        return


def kill_all(group: int | None, marker: bytes) -> None:
    """SIGKILL the program's process group and every process carrying the token."""
    if group is not None:
        _quietly(posix.killpg, group, _signal.SIGKILL)
    if not marker:
        return
    for _ in range(10):  # a process may fork while we look: look again until none is left
        pids = token_holders(marker)
        if not pids:
            return
        for pid in pids:
            _quietly(posix.kill, pid, _signal.SIGKILL)


def _join(directory: bytes, name: bytes) -> bytes:
    return name if not directory else directory.rstrip(b"/") + b"/" + name


def execvpe(program: list[bytes], env: dict[bytes, bytes]) -> None:
    """``os.execvpe`` without the os module: search the environment's PATH, as it does."""
    name = program[0]
    if b"/" in name:
        posix.execve(name, program, env)
    first: OSError | None = None
    last: OSError = FileNotFoundError(2, "No such file or directory")
    for directory in env.get(b"PATH", DEFAULT_PATH).split(b":"):
        try:
            posix.execve(_join(directory, name), program, env)
        except (FileNotFoundError, NotADirectoryError) as exc:
            last = exc
        except OSError as exc:
            last = exc
            first = first or exc
    raise first or last


class Order:
    """One run, as read from the command descriptor."""

    def __init__(self, body: bytes) -> None:
        fields = body.split(b"\0")
        self.marker, memory, self.cleanup, self.cwd, count = fields[:5]
        self.memory_mb = int(memory)
        n = int(count)
        self.program = fields[5 : 5 + n]
        pairs = (entry.partition(b"=") for entry in fields[5 + n :])
        self.env = {key: value for key, _, value in pairs}


def _exec_child(order: Order, status: int, errors: int, mask: "set[int]", parent: int) -> None:
    """In the forked child: own session, memory limit, death signal, then exec (never returns)."""
    try:
        for s in (*STOPS, _signal.SIGINT):
            _signal.signal(s, _signal.SIG_DFL)
        _signal.pthread_sigmask(_signal.SIG_SETMASK, mask)  # the program's: as planhrc's
        posix.close(status)
        posix.setsid()
        if order.memory_mb > 0:
            limit = order.memory_mb * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        set_parent_death_signal(_signal.SIGKILL)  # if the supervisor itself is killed
        if posix.getppid() != parent:  # it was, before the death signal was armed
            return
        execvpe(order.program, order.env)
    except Exception as exc:
        text = getattr(exc, "strerror", None) or str(exc)
        _quietly(posix.write, errors, f"{getattr(exc, 'errno', 0) or 0} {text}".encode())
    finally:
        posix._exit(127)


def spawn(order: Order, status: int, mask: "set[int]") -> int:
    """Start the program, with signal mask ``mask``; its pid, or OSError (with the errno the exec
    failed with). The stop signals are blocked on return: the caller unblocks them once it holds
    the pid, so that a stop can kill the program's group, not miss a program just started."""
    read_end, write_end = posix.pipe()  # close-on-exec: EOF at once when the exec succeeds
    me = posix.getpid()
    _signal.pthread_sigmask(_signal.SIG_BLOCK, STOPS)
    pid = posix.fork()
    if pid == 0:
        posix.close(read_end)
        _exec_child(order, status, write_end, mask, me)
    posix.close(write_end)
    try:
        failure = posix.read(read_end, 4096).decode(errors="replace")
    finally:
        posix.close(read_end)
    if failure:
        posix.waitpid(pid, 0)
        number, _, text = failure.partition(" ")
        raise OSError(int(number) if number.isdigit() else 0, text)
    return pid


def vm_peak_kb(pid: int) -> int:
    """The process's peak address space (``VmPeak`` of /proc/PID/status) in kB; 0 if unknown."""
    try:
        fd = posix.open(f"/proc/{pid}/status", posix.O_RDONLY)
    except OSError:
        return 0
    try:
        text = posix.read(fd, 65536)
    except OSError:
        return 0
    finally:
        posix.close(fd)
    for line in text.split(b"\n"):
        if line.startswith(b"VmPeak:"):
            digits = line.split()[1:2]
            return int(digits[0]) if digits and digits[0].isdigit() else 0
    return 0


class PeakWatch:
    """A thread that keeps the largest ``VmPeak`` of a running program (the wait stays exact)."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.peak_kb = 0
        self.running = True
        _thread.start_new_thread(self._watch, ())

    def _watch(self) -> None:
        delay = 0.0005
        while self.running:
            peak = vm_peak_kb(self.pid)
            if self.running and peak > self.peak_kb:
                self.peak_kb = peak
            time.sleep(delay)
            delay = min(PEAK_EVERY_S, delay * 2)

    def stop(self, maxrss_kb: int) -> int:
        """Stop watching (the program has been reaped); the peak in kB."""
        self.running = False
        return max(self.peak_kb, maxrss_kb)


def _read_exactly(fd: int, size: int) -> bytes | None:
    data = b""
    while len(data) < size:
        chunk = posix.read(fd, size - len(data))
        if not chunk:
            return None
        data += chunk
    return data


def read_order(fd: int) -> Order | None:
    """The command, or None at an end of file before a whole one (nothing to run)."""
    header = _read_exactly(fd, HEADER)
    body = _read_exactly(fd, int(header)) if header is not None and header.isdigit() else None
    return None if body is None else Order(body)


def _report(fd: int, line: str) -> None:
    _quietly(posix.write, fd, (line + "\n").encode())


def _errno_line(word: str, exc: OSError) -> str:
    return f"{word} {exc.errno or 0} {exc.strerror or exc}"


def supervise(argv: list[str]) -> int:
    """``--parent PID --status FD --command FD``: wait for the command, run it, report."""
    opts = dict(zip(argv[::2], argv[1::2], strict=True))
    parent, status, command = int(opts["--parent"]), int(opts["--status"]), int(opts["--command"])
    for fd in (status, command):
        posix.set_inheritable(fd, False)

    def stop(signum: int, frame: object) -> None:
        # once: the death signal may come again (it follows the parent thread by thread as a
        # multi-threaded planhrc dies), and a second raise would cut the cleanup short
        for s in STOPS:
            _signal.signal(s, _signal.SIG_IGN)
        raise _Stop(signum)

    for s in STOPS:
        _signal.signal(s, stop)
    # planhrc's thread may block signals, and the mask is inherited: ours must arrive
    mask = _signal.pthread_sigmask(_signal.SIG_UNBLOCK, STOPS)
    _signal.signal(_signal.SIGINT, _signal.SIG_IGN)  # Ctrl-C is planhrc's to handle
    order: Order | None = None
    child: int | None = None
    rc = 0
    try:
        set_parent_death_signal(_signal.SIGUSR1)
        if posix.getppid() != parent:  # planhrc died before the death signal was armed
            raise _Stop(_signal.SIGUSR1)
        order = read_order(command)
        if order is None:  # planhrc retired this spare, or is gone
            return 0
        posix.close(command)
        _report(status, "go")
        try:
            posix.chdir(order.cwd)
        except OSError as exc:
            _report(status, _errno_line("cwd", exc))
            return 127
        start = time.perf_counter()
        try:
            child = spawn(order, status, mask)
        except OSError as exc:
            _report(status, _errno_line("error", exc))
            return 127
        finally:
            _signal.pthread_sigmask(_signal.SIG_UNBLOCK, STOPS)  # a stop now finds its group
        _report(status, f"pid {child}")
        watch = PeakWatch(child)
        _, code, usage = posix.wait4(child, 0)
        wall = time.perf_counter() - start
        peak = watch.stop(usage.ru_maxrss)
        rc = posix.waitstatus_to_exitcode(code)
        kill_all(child, order.marker)  # descendants left behind, in the group or escaped from it
        times = f"{usage.ru_utime:.6f} {usage.ru_stime:.6f} {wall:.6f}"
        _report(status, f"rusage {times} {peak}")
    except _Stop as request:
        kill_all(child, order.marker if order is not None else b"")
        if child is not None:
            _quietly(posix.waitpid, child, 0)
        gone = request.signum == _signal.SIGUSR1 or posix.getppid() != parent
        if gone and order is not None and order.cleanup:
            import shutil

            shutil.rmtree(order.cleanup, ignore_errors=True)
        return 128 + request.signum
    if rc < 0:  # die the program's death, without a core file
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        for s in STOPS:
            _signal.signal(s, _signal.SIG_DFL)
        if -rc not in (_signal.SIGKILL, _signal.SIGSTOP):  # these two have no handler to reset
            _signal.signal(-rc, _signal.SIG_DFL)
        _signal.pthread_sigmask(_signal.SIG_UNBLOCK, {-rc})
        posix.kill(posix.getpid(), -rc)
    return rc


if __name__ == "__main__":
    posix._exit(supervise(sys.argv[1:]))  # nothing to flush: skip the interpreter's finalisation
