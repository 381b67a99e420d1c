"""Every Python module a package imports is declared in its package.xml, with the rosdep key a ROS user installs.

`rosdep install --from-paths src --ignore-src -y` installs what package.xml declares, nothing else: a module that
a node, script or test imports without a declaration works here (someone installed it) and fails on the next
machine. For every package of this repository the modules imported by its Python files (src/, scripts/, nodes,
test/) are mapped to rosdep keys; each must be a dependency of the package (exec, or test for files under
test/). Modules of the standard library and the package's own files do not count.
"""
import ast
import os
import sys
import sysconfig
import unittest

import rospkg
from catkin_pkg.packages import find_packages

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))

# Python modules that are not ROS packages -> their rosdep keys (rosdistro's rosdep/python.yaml).
THIRD_PARTY = {
    'catkin_pkg': 'python3-catkin-pkg',
    'cv2': 'python3-opencv',
    'matplotlib': 'python3-matplotlib',
    'nose': 'python3-nose',
    'numpy': 'python3-numpy',
    'pytest': 'python3-pytest',
    'rospkg': 'python3-rospkg',
    'setuptools': 'python3-setuptools',
    'yaml': 'python3-yaml',
}
# Keys of package.xml that are not ROS packages: each is in rosdistro's rosdep/base.yaml or rosdep/python.yaml
# (checked against ros/rosdistro of 2026-08-22). A new one must be looked up there before it is added here.
SYSTEM_KEYS = set(THIRD_PARTY.values()) | {'eigen', 'gtest', 'libjpeg', 'libopencv-dev', 'libpcl-all-dev'}
# ROS packages that this machine may not have installed: the drivers' (../shared/vendor, compat/).
DRIVER_PACKAGES = {'control_msgs', 'wsg_50_common', 'wsg_50_driver'}
STDLIB = sysconfig.get_paths()['stdlib']


def is_stdlib(module):
    if module in sys.builtin_module_names or module == '__future__':
        return True
    names = getattr(sys, 'stdlib_module_names', None)  # Python >= 3.10
    if names is not None:
        return module in names
    try:
        import importlib.util
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return False
    origin = getattr(spec, 'origin', None) or ''
    return origin in ('built-in', 'frozen') or (origin.startswith(STDLIB) and 'packages' not in origin)


def python_files(package_dir):
    """Python sources of a package: *.py and extension-less executables with a python shebang."""
    for folder, dirs, files in os.walk(package_dir):
        dirs[:] = [d for d in dirs if not d.startswith('.') and d != '__pycache__']
        for name in files:
            path = os.path.join(folder, name)
            if name == 'setup.py':
                continue  # catkin_python_setup's, a build tool's concern
            if name.endswith('.py'):
                yield path
            elif '.' not in name and os.access(path, os.X_OK):
                with open(path, 'rb') as f:
                    if b'python' in f.readline():
                        yield path


def imported_modules(path):
    with open(path, 'rb') as f:
        tree = ast.parse(f.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split('.')[0], node.lineno
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split('.')[0], node.lineno


def local_modules(package_dir):
    """Modules the package's own files provide (test helpers next to the tests, its Python package)."""
    names = set()
    for folder, dirs, files in os.walk(package_dir):
        names.update(n[:-3] for n in files if n.endswith('.py'))
        names.update(dirs)
    return names


class DependenciesTest(unittest.TestCase):

    def test_every_import_is_a_declared_dependency(self):
        packages = find_packages(ROOT)
        self.assertTrue(packages, 'no package found under %s' % ROOT)
        ours = set(p.name for p in packages.values())
        missing = []
        for rel, pkg in sorted(packages.items()):
            package_dir = os.path.join(ROOT, rel)
            run = set(d.name for d in pkg.exec_depends + pkg.build_export_depends + pkg.buildtool_depends)
            test = run | set(d.name for d in pkg.test_depends + pkg.build_depends)
            local = local_modules(package_dir) - ours
            for path in python_files(package_dir):
                in_test = os.sep + 'test' + os.sep in path
                for module, line in imported_modules(path):
                    if module == pkg.name or module in local or is_stdlib(module):
                        continue
                    key = THIRD_PARTY.get(module, module)
                    if key not in (test if in_test else run):
                        missing.append('%s:%d imports %s: add <%s>%s</%s> to %s/package.xml' % (
                            os.path.relpath(path, ROOT), line, module, 'test_depend' if in_test else 'exec_depend',
                            key, 'test_depend' if in_test else 'exec_depend', rel))
        self.assertFalse(missing, 'undeclared dependencies:\n  ' + '\n  '.join(missing))

    def test_third_party_modules_are_known(self):
        # A module that is neither ours, a ROS package nor in THIRD_PARTY would be mapped to a key of its own
        # name, which rosdep does not know: catch it here rather than on a lab machine.
        ros = set(rospkg.RosPack().list())
        packages = find_packages(ROOT)
        ours = set(p.name for p in packages.values())
        unknown = []
        for rel, pkg in sorted(packages.items()):
            package_dir = os.path.join(ROOT, rel)
            local = local_modules(package_dir) - ours
            for path in python_files(package_dir):
                for module, line in imported_modules(path):
                    if module in local or module in ours or module in THIRD_PARTY or is_stdlib(module):
                        continue
                    if module not in ros:
                        unknown.append('%s:%d imports %s' % (os.path.relpath(path, ROOT), line, module))
        self.assertFalse(unknown, 'modules with no rosdep key in THIRD_PARTY:\n  ' + '\n  '.join(unknown))

    def test_every_key_resolves(self):
        # A key that is neither a ROS package nor a known system key stops `rosdep install` on a lab machine.
        ros = set(rospkg.RosPack().list()) | DRIVER_PACKAGES
        unknown = []
        for rel, pkg in sorted(find_packages(ROOT).items()):
            for dep in (pkg.build_depends + pkg.buildtool_depends + pkg.build_export_depends + pkg.exec_depends +
                        pkg.test_depends + pkg.doc_depends):
                if dep.name not in ros and dep.name not in SYSTEM_KEYS:
                    unknown.append('%s/package.xml: %s' % (rel, dep.name))
        self.assertFalse(unknown, 'keys that are neither ROS packages nor known rosdep keys:\n  ' +
                         '\n  '.join(unknown))


if __name__ == '__main__':
    unittest.main()
