"""Helpers shared by the driver's rostests: load the nodelet into a manager, collect what it publishes."""
import signal
import subprocess
import sys
import tempfile
import threading
import time

import roslib.packages
import rospkg
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from nodelet.srv import NodeletLoad, NodeletUnload
from sensor_msgs.msg import CameraInfo, Image


class Recorder(object):
    """Keeps every Image and CameraInfo of a namespace and the driver's diagnostics, with arrival times."""

    def __init__(self, ns):
        self.lock = threading.Lock()
        self.images, self.arrivals, self.infos, self.diagnostics = [], [], [], []
        self.subs = [rospy.Subscriber(ns + '/image_raw', Image, self._image, queue_size=500),
                     rospy.Subscriber(ns + '/camera_info', CameraInfo, self._info, queue_size=500),
                     rospy.Subscriber('/diagnostics', DiagnosticArray, self._diag, queue_size=50)]

    def _image(self, msg):
        with self.lock:
            self.images.append(msg)
            self.arrivals.append(time.monotonic())

    def _info(self, msg):
        with self.lock:
            self.infos.append(msg)

    def _diag(self, msg):
        with self.lock:
            self.diagnostics.extend(msg.status)

    def count(self):
        with self.lock:
            return len(self.images)

    def statuses(self, hardware_id=None, name_part=''):
        with self.lock:
            return [s for s in self.diagnostics
                    if (hardware_id is None or s.hardware_id == hardware_id) and name_part in s.name]

    def close(self):
        for s in self.subs:
            s.unregister()


def load_nodelet(manager, name, params):
    """Sets the nodelet's private parameters and loads gelsight_driver/GelSightNodelet as `name`."""
    for key, value in params.items():
        rospy.set_param(name + '/' + key, value)
    rospy.wait_for_service(manager + '/load_nodelet', 20.0)
    load = rospy.ServiceProxy(manager + '/load_nodelet', NodeletLoad)
    return load(name=name, type='gelsight_driver/GelSightNodelet', remap_source_args=[], remap_target_args=[],
                my_argv=[], bond_id='').success


def unload_nodelet(manager, name):
    unload = rospy.ServiceProxy(manager + '/unload_nodelet', NodeletUnload)
    return unload(name=name).success


def make_video(path, *args):
    """Runs the package's make_test_video tool (the same one users have)."""
    tool = rospkg.RosPack().get_path('gelsight_driver') + '/scripts/make_test_video'
    subprocess.check_call([sys.executable, tool, path] + [str(a) for a in args])


NODE = roslib.packages.find_node('gelsight_driver', 'gelsight_driver_node')[0]


class Node(object):
    """The driver node as a child process, with its output collected in a file."""

    def __init__(self, name, params):
        self.log = tempfile.NamedTemporaryFile(prefix='gelsight_%s_' % name, suffix='.log', delete=False)
        args = [NODE, '__name:=' + name, '__ns:=/' + name] + ['_%s:=%s' % kv for kv in params.items()]
        self.proc = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT)

    def output(self):
        with open(self.log.name) as f:
            return f.read()

    def wait(self, timeout):
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def interrupt(self, timeout=15.0):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        code = self.wait(timeout)
        if code is None:
            self.proc.kill()
        return code
