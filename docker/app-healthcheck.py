#!/usr/bin/env python3
"""Health check of the app container: the GUI's HTTP server answers on its port.

With ``SATI_TOKEN`` set (compose passes it through), ``GET /?token=...`` must return 2xx: the
server is up and accepts the operator's token. Without it the GUI made up its own token, which
this check cannot know, so any HTTP answer (a 401/403 included) counts: the server is up.

Usage: app-healthcheck.py [PORT [HOST]]   (defaults 7000 127.0.0.1)
"""

from __future__ import annotations

import os
import sys
import urllib.error
import urllib.parse
import urllib.request


def main(argv: list[str]) -> int:
    port = int(argv[1]) if len(argv) > 1 else 7000
    host = argv[2] if len(argv) > 2 else "127.0.0.1"
    token = os.environ.get("SATI_TOKEN", "")
    url = f"http://{host}:{port}/"
    if token:
        url += "?" + urllib.parse.urlencode({"token": token})
    try:
        with urllib.request.urlopen(url, timeout=4) as response:
            status = response.status
    except urllib.error.HTTPError as e:
        status = e.code
    except OSError as e:
        print(f"sati app: no HTTP answer on {host}:{port}: {e}", file=sys.stderr)
        return 1
    healthy = 200 <= status < 300 if token else status < 500
    print(f"sati app: HTTP {status} on {host}:{port} ({'healthy' if healthy else 'unhealthy'})")
    return 0 if healthy else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
