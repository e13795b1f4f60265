"""A study's runs on a Dask distributed cluster, through its ``concurrent.futures`` executor.

``afcsim study KIND --scheduler ADDRESS`` connects a Dask client to the scheduler at
ADDRESS and hands the study's run specs to ``Client.get_executor()``: the same specs, the
same run function and the same runner (:func:`jsbsim_bridge.studies.runner.run_study`) as
the local processes, so the runs' files are the same bit for bit. Dask is an optional
extra (``pip install "afcsim[dask]"``, which installs ``distributed``).

What the cluster needs: workers with the same afcsim installed (checked when the study
starts), and, for the runs to write straight into the study folder and for Ctrl-C to stop
their runs, that folder at the same path on a shared file system (otherwise the workers
send each run's files back; see :mod:`jsbsim_bridge.studies.runner`).
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import contextlib
import logging
import socket
import sys
from collections.abc import Iterator
from typing import Any

from jsbsim_bridge.errors import AfcsimError

SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
"""The environment variable that names the scheduler when ``--scheduler`` is not given
(Dask's own name for it)."""

CONNECT_TIMEOUT_S = 10.0
"""How long a study waits for the scheduler to answer [s]."""


def installed_version() -> str:
    """The afcsim version installed where this runs (a worker, when sent there)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("afcsim")
    except PackageNotFoundError:
        return "unknown"


@contextlib.contextmanager
def cluster_executor(
    address: str,
    *,
    source: str = "--scheduler",
    timeout_s: float = CONNECT_TIMEOUT_S,
    quiet: bool = True,
) -> Iterator[cf.Executor]:
    """A Dask client's ``concurrent.futures`` executor on the scheduler at ``address``.

    Parameters
    ----------
    address
        The scheduler's address, e.g. ``tcp://10.0.0.5:8786`` (``tcp://`` if no scheme).
    source
        Where the address came from, for the messages (the option or the variable).
    timeout_s
        How long to wait for the scheduler [s].
    quiet
        Keep Dask's own log (its tracebacks when the scheduler goes away, its reconnection
        attempts) off stderr: the study reports what becomes of every run itself.

    Raises
    ------
    AfcsimError
        Dask is not installed, the address is malformed, the scheduler does not answer
        within ``timeout_s``, or its workers run another afcsim (or none).
    """
    try:
        import distributed
    except ImportError:
        raise AfcsimError(
            f'{source} needs Dask, which is not installed: pip install "afcsim[dask]"'
        ) from None
    with _quiet_dask_logs() if quiet else contextlib.nullcontext():
        _reach(address, source, timeout_s)
        # Reached a moment ago: a client that then fails to start is a rare race, not worth
        # the noise a half-started client makes when it is collected.
        client = distributed.Client(address, timeout=timeout_s, set_as_default=False)
        try:
            _check_workers(client, address)
            # Not pure: a run writes files, so a resubmitted run must be flown again,
            # never answered from a result the cluster still holds.
            yield client.get_executor(pure=False)
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=timeout_s)


@contextlib.contextmanager
def _quiet_dask_logs() -> Iterator[None]:
    """Only Dask's critical log records reach its handlers while inside.

    Dask configures levels on several of its loggers (``distributed``,
    ``distributed.client``, ...), so each one's level is raised, and restored after.
    """
    loggers = [logging.getLogger("distributed")] + [
        logger
        for name, logger in logging.root.manager.loggerDict.items()
        if name.startswith("distributed.") and isinstance(logger, logging.Logger)
    ]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def _reach(address: str, source: str, timeout_s: float) -> None:
    """Check that a Dask scheduler answers at ``address``, within ``timeout_s``.

    A refused TCP connection fails at once (Dask would retry it until its timeout); the
    handshake then goes through Dask's own connection code, with the security settings of
    the Dask configuration, as the client's does.
    """
    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend
    from distributed.security import Security

    try:
        scheme, location = parse_address(address)
        get_backend(scheme)
        host, port = parse_host_port(location)
    except ValueError as exc:
        raise AfcsimError(f"{source} {address!r} is not a scheduler address: {exc}") from None
    unreachable = f"cannot reach the Dask scheduler at {address} ({source})"
    if scheme == "tcp":
        try:
            socket.create_connection((host, port), timeout=timeout_s).close()
        except TimeoutError:
            raise AfcsimError(f"{unreachable}: no answer within {timeout_s:g} s") from None
        except OSError as exc:
            reason = exc.strerror or str(exc) or type(exc).__name__
            raise AfcsimError(f"{unreachable}: {reason.lower()}") from None

    async def handshake() -> None:
        args = Security().get_connection_args("client")
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s, **args), timeout_s)
        await comm.close()

    try:
        asyncio.run(handshake())
    except TimeoutError:
        raise AfcsimError(f"{unreachable}: no answer within {timeout_s:g} s") from None
    except OSError as exc:  # refused or reset
        reason = " ".join(str(exc).rpartition(": ")[2].split()) or type(exc).__name__
        raise AfcsimError(f"{unreachable}: {reason}") from None
    except Exception:  # a reply in another protocol
        raise AfcsimError(f"{unreachable}: what answers there is not a Dask scheduler") from None


def _check_workers(client: Any, address: str) -> None:
    """Refuse workers that cannot fly afcsim's runs, or fly another version of them; say
    on stderr what the study runs on."""
    mine = installed_version()
    try:
        theirs = client.run(installed_version)
    except Exception as exc:
        raise AfcsimError(
            f"the Dask workers at {address} cannot run afcsim ({type(exc).__name__}: "
            f"{exc}); install afcsim {mine} where they run"
        ) from None
    other = sorted({v for v in theirs.values() if v != mine})
    if other:
        raise AfcsimError(
            f"the Dask workers at {address} run afcsim {', '.join(other)}, this machine "
            f"{mine}: install the same version on both"
        )
    if theirs:
        threads = sum(client.nthreads().values())
        print(
            f"afcsim: on the Dask cluster at {address}: {len(theirs)} workers, {threads} threads",
            file=sys.stderr,
        )
    else:
        print(
            f"afcsim: the Dask scheduler at {address} has no workers yet; the runs wait for one",
            file=sys.stderr,
        )
