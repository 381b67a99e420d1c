"""The package's promise (its __init__): every module but the ROS layers imports without ROS.

Each module is imported in a fresh interpreter in which rospy, rosbag, genpy, roslib and every ``*_msgs`` / ``*_srvs``
Python package cannot be imported. The ROS layers are the ``*_node`` modules and ``dataset``, which writes rosbags.
"""
import os
import subprocess
import sys
import unittest

PACKAGE = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'src', 'tactile_sim')
ROS_LAYERS = {'dataset'}

BLOCKER = r'''
import importlib.abc, sys
class NoRos(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        top = name.split('.')[0]
        if top in ('rospy', 'rosbag', 'genpy', 'roslib', 'rosgraph', 'actionlib') or top.endswith(('_msgs', '_srvs')) \
                or top in ('wsg_50_common',):
            raise ImportError('%s: ROS is not available in this check' % name)
        return None
sys.meta_path.insert(0, NoRos())
sys.path.insert(0, SRC_DIR)
import importlib
importlib.import_module('tactile_sim.' + sys.argv[1])
'''


def _modules():
    return sorted(name[:-3] for name in os.listdir(PACKAGE) if name.endswith('.py') and name != '__init__.py')


def _import_without_ros(module):
    code = BLOCKER.replace('SRC_DIR', repr(os.path.abspath(os.path.join(PACKAGE, '..'))))
    return subprocess.run([sys.executable, '-c', code, module], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=120)


class ImportWithoutRosTest(unittest.TestCase):

    def test_every_module_but_the_ros_layers_imports_without_ros(self):
        free = [m for m in _modules() if not m.endswith('_node') and m not in ROS_LAYERS]
        self.assertGreaterEqual(len(free), 10, free)
        for module in free:
            run = _import_without_ros(module)
            self.assertEqual(run.returncode, 0, '%s needs ROS:\n%s' % (module, run.stderr[-2000:]))

    def test_the_check_does_block_ros(self):
        # Without this the test above could pass in an interpreter that simply has ROS.
        for module in ['world_node', 'dataset']:
            run = _import_without_ros(module)
            self.assertNotEqual(run.returncode, 0, module)
            self.assertIn('ROS is not available', run.stderr)

    def test_the_package_docstring_names_the_ros_layers(self):
        import tactile_sim
        self.assertIn('_node', tactile_sim.__doc__)
        for module in ROS_LAYERS:
            self.assertIn('`%s`' % module, tactile_sim.__doc__)


if __name__ == '__main__':
    unittest.main()
