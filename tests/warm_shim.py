"""``srbp`` in a warm test run's job: hand the command to the server (:mod:`tests.warm_jobs`).

Run as ``python -I -S warm_shim.py SOCKET SCRIPT ARGS...``: sends ARGS, the working folder,
the environment, the umask and file descriptors 0, 1 and 2 to the server at SOCKET, waits for
the command's exit status and exits with it (128 + N for a command killed by signal N, as a
shell reports it). Standard library only.
"""

import json
import os
import socket
import struct
import sys


def main() -> int:
    sock_path, script, *argv = sys.argv[1:]
    umask = os.umask(0)
    os.umask(umask)
    payload = json.dumps({"argv": argv, "script": script, "cwd": os.getcwd(),
                          "env": dict(os.environ), "umask": umask}).encode()
    conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    conn.connect(sock_path)
    socket.send_fds(conn, [struct.pack("!Q", len(payload))], [0, 1, 2])
    conn.sendall(payload)
    reply = b""
    while len(reply) < 4:
        chunk = conn.recv(4 - len(reply))
        if not chunk:
            print("srbp (warm test run): the server closed the connection", file=sys.stderr)
            return 1
        reply += chunk
    code = struct.unpack("!i", reply)[0]
    return 128 - code if code < 0 else code


if __name__ == "__main__":
    sys.exit(main())
