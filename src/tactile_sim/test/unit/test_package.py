"""The package imports without ROS."""
import unittest


class ImportTest(unittest.TestCase):

    def test_import(self):
        import tactile_sim
        self.assertTrue(tactile_sim.__doc__)
