"""Embed the redundancy-lab dashboard in a viser server of your own.

Your server keeps what it shows to every tab (here a label and a marker at the circle's
centre); each tab that connects also gets the dashboard's own controls, plots and arm.
Run it and open the printed URL; ``--seconds N`` stops it after N seconds.
"""

import argparse
import time

import viser

from redundancy_lab.app.dashboard import attach
from redundancy_lab.core import PAPER

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--port", type=int, default=8080, help="port (0 picks a free one)")
parser.add_argument("--seconds", type=float, default=None, help="stop after this many seconds (default: run until Ctrl-C)")
args = parser.parse_args()

server = viser.ViserServer(host="127.0.0.1", port=args.port, verbose=False)
server.scene.add_icosphere("/my/centre", radius=0.08, color=(220, 40, 40), position=(PAPER.center, 0.0, 0.0))
server.scene.add_label("/my/centre/label", "Task 1's centre (C, 0)")
dashboard = attach(server, host="127.0.0.1")
print(f"dashboard embedded: http://127.0.0.1:{server.get_port()}/", flush=True)
try:
    if args.seconds is None:
        server.sleep_forever()
    else:
        time.sleep(args.seconds)
except KeyboardInterrupt:
    pass
finally:
    dashboard.stop()
