// Standalone GelSight driver: loads gelsight_driver/GelSightNodelet into this process. Exits non-zero when
// the nodelet meets a fatal error (a bad video file, bad parameters), so that scripts and roslaunch see it.
#include <nodelet/loader.h>
#include <ros/ros.h>

#include "gelsight_driver/exit_status.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "gelsight_driver");
  gelsight_driver::setStandalone(true);

  nodelet::Loader loader(false);
  const nodelet::M_string remappings(ros::names::getRemappings());
  const nodelet::V_string nodelet_argv;
  if (!loader.load(ros::this_node::getName(), "gelsight_driver/GelSightNodelet", remappings, nodelet_argv))
  {
    ROS_FATAL("Could not load gelsight_driver/GelSightNodelet; is the workspace built and sourced?");
    return 2;
  }
  if (gelsight_driver::exitStatus() == 0)
  {
    ros::spin();
  }
  loader.clear();
  return gelsight_driver::exitStatus();
}
