"""Opening the Zenoh session shared by the node and its robot-side clients.

The default network is one machine's loopback, with nothing discovered by multicast:

* the node opens a ``"router"``-mode session that **listens on tcp/127.0.0.1:<port>** only
  (7447 by default) — a Python session in router mode routes between its clients, no
  ``zenohd`` needed;
* a client opens a ``"peer"``-mode session that listens nowhere and **connects to
  tcp/127.0.0.1:<port>**; it may start before the node (it keeps retrying in the background) and
  reconnects when the node restarts;
* **multicast scouting is off** on both, so nothing on the LAN is found or answered.

Anything else (other hosts, TLS, access control) is a Zenoh JSON5 configuration file given as
``config`` (see docs/deploy.md). Zenoh itself (the ``deploy`` extra) is imported only here and
only when a session is opened.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

DEFAULT_PORT = 7447
# s: the node's default --max-age (and a client's until the node's status says otherwise)
DEFAULT_MAX_AGE = 0.2
LOOPBACK = "127.0.0.1"


class DeployError(RuntimeError):
    """Zenoh is missing, a configuration does not load, or a session cannot open."""


def _zenoh() -> Any:
    try:
        import zenoh
    except ImportError as e:  # pragma: no cover - the deploy extra is installed in CI
        raise DeployError(f"Zenoh is not installed ({e}); pip install 'reactask[deploy]'"
                          ) from None
    return zenoh


def loopback_config(port: int = DEFAULT_PORT, *, listen: bool,
                    connect: Sequence[str] = ()) -> Any:
    """A ``zenoh.Config`` on this machine's loopback, multicast scouting off.

    ``listen=True`` (the node): router mode, listening on ``tcp/127.0.0.1:<port>`` and nowhere
    else; ``connect`` may add endpoints of other routers (several cells on one network).
    ``listen=False`` (a client): peer mode, listening nowhere, connecting to
    ``tcp/127.0.0.1:<port>`` (plus ``connect``).
    """
    if not 0 < int(port) < 65536:
        raise DeployError(f"port must be 1..65535, got {port}")
    zenoh = _zenoh()
    c = zenoh.Config()
    endpoint = f"tcp/{LOOPBACK}:{int(port)}"
    if listen:
        c.insert_json5("mode", json.dumps("router"))
        c.insert_json5("listen/endpoints", json.dumps([endpoint]))
        c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    else:
        c.insert_json5("mode", json.dumps("peer"))
        c.insert_json5("listen/endpoints", json.dumps([]))
        c.insert_json5("connect/endpoints", json.dumps([endpoint, *connect]))
    c.insert_json5("scouting/multicast/enabled", "false")
    return c


def load_config(config: Any) -> Any:
    """A ``zenoh.Config`` from a ``zenoh.Config`` (returned as is), a JSON5 file's path, or a
    mapping (the configuration as a dict)."""
    zenoh = _zenoh()
    if isinstance(config, zenoh.Config):
        return config
    if isinstance(config, Mapping):
        try:
            return zenoh.Config.from_json5(json.dumps(config))
        except Exception as e:  # zenoh raises ZError or ValueError
            raise DeployError(f"invalid Zenoh configuration: {e}") from None
    if isinstance(config, (str, Path)):
        path = Path(config)
        if not path.is_file():
            raise DeployError(f"no Zenoh configuration file {path}")
        try:
            return zenoh.Config.from_json5(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as e:
            raise DeployError(f"cannot read {path}: {e}") from None
        except Exception as e:
            raise DeployError(f"{path}: invalid Zenoh configuration: {e}") from None
    raise DeployError(f"config must be a zenoh.Config, a JSON5 file or a dict, got "
                      f"{type(config).__name__}")


def listen_endpoints(config: Any) -> list[str]:
    """The endpoints a configuration listens on (for the node's start-up line)."""
    cfg = load_config(config)
    try:
        eps = json.loads(cfg.get_json("listen/endpoints"))
        mode = json.loads(cfg.get_json("mode")) or "peer"
    except Exception:  # pragma: no cover - a Config always has these keys
        return []
    if isinstance(eps, dict):  # per-mode defaults: {"router": [...], "peer": [...]}
        eps = eps.get(mode, [])
    return [str(e) for e in eps or []]


def open_session(config: Any = None, *, port: int = DEFAULT_PORT, listen: bool = True) -> Any:
    """Open a Zenoh session: ``config`` (see :func:`load_config`), or
    ``loopback_config(port, listen=listen)`` when None. Errors (a port in use, a bad
    configuration) become :class:`DeployError` with Zenoh's reason."""
    zenoh = _zenoh()
    cfg = loopback_config(port, listen=listen) if config is None else load_config(config)
    try:
        return zenoh.open(cfg)
    except Exception as e:
        where = ", ".join(listen_endpoints(cfg)) or "its endpoints"
        raise DeployError(f"cannot open a Zenoh session listening on {where}: {e}") from None


KEY_PREFIX = "reactask"


def cell_prefix(cell: str) -> str:
    """``reactask/<cell>``, after checking that ``cell`` is one plain key chunk."""
    check_name(cell, "cell")
    return f"{KEY_PREFIX}/{cell}"


def check_name(name: str, what: str) -> str:
    """A cell or robot name is one Zenoh key chunk: letters, digits, ``_ - .``."""
    ok = (isinstance(name, str) and name != "" and len(name) <= 128
          and all(ch.isascii() and (ch.isalnum() or ch in "_-.") for ch in name))
    if not ok:
        raise DeployError(f"{what} name must be letters, digits, '_', '-' or '.', got {name!r}")
    return name
