"""A minimal MJPEG-over-HTTP server (as mjpg_streamer serves a GelSight R1.5), for the reconnect tests."""
import http.server
import socketserver
import threading
import time

import cv2
import numpy as np

BOUNDARY = b'gelsightframe'


class MjpegServer(object):
    """Serves rendered frames as multipart/x-mixed-replace at `fps` on 127.0.0.1:port until stop().

    With `corrupt_every` n > 0, every n-th frame is a JPEG cut to half its length (as a flaky link delivers it).
    """

    def __init__(self, port, fps=30.0, size=(640, 480), corrupt_every=0):
        self.port, self.fps, self.size, self.corrupt_every = port, fps, size, corrupt_every
        self.server = None
        self.thread = None
        self.running = threading.Event()

    def _frame(self, i):
        w, h = self.size
        img = np.full((h, w, 3), 150, np.uint8)
        cv2.circle(img, (int(w / 2 + 100 * np.cos(i / 10.0)), h // 2), 20, (30, 30, 30), -1)
        return cv2.imencode('.jpg', img)[1].tobytes()

    def start(self):
        outer = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_GET(self):
                self.send_response(200)
                self.send_header('Content-Type', 'multipart/x-mixed-replace; boundary=%s' % BOUNDARY.decode())
                self.end_headers()
                i = 0
                try:
                    while outer.running.is_set():
                        jpg = outer._frame(i)
                        if outer.corrupt_every and i % outer.corrupt_every == outer.corrupt_every - 1:
                            jpg = jpg[:len(jpg) // 2]
                        self.wfile.write(b'--' + BOUNDARY + b'\r\nContent-Type: image/jpeg\r\nContent-Length: '
                                         + str(len(jpg)).encode() + b'\r\n\r\n' + jpg + b'\r\n')
                        i += 1
                        time.sleep(1.0 / outer.fps)
                except (BrokenPipeError, ConnectionResetError):
                    pass

        class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
            allow_reuse_address = True
            daemon_threads = True

        self.running.set()
        self.server = Server(('127.0.0.1', self.port), Handler)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def stop(self):
        self.running.clear()
        if self.server:
            self.server.shutdown()
            self.server.server_close()
            self.server = None
