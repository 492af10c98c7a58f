// One plugin library, four factories: the simulated cell and its camera, arm and gripper.
#include <boost/dll/alias.hpp>
#include <pilegrasp/sim/sim_devices.hpp>

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<pilegrasp::sim::SimCell>("sim_mujoco", "1.0.0",
                                                          "MuJoCo 2.2.2 work cell: table, workspace, bin, random pile (paper11 | random:N | meshes:DIR)"),
    pilegrasp::make_plugin_entry<pilegrasp::sim::SimKinect>("sim_kinect", "1.0.0",
                                                            "ray-cast 640x480 RGB-D from above with the Kinect v1 noise model"),
    pilegrasp::make_plugin_entry<pilegrasp::sim::SimUr5>("sim_ur5", "1.0.0",
                                                         "straight-line tool moves checked by UR5 analytic IK"),
    pilegrasp::make_plugin_entry<pilegrasp::sim::Sim2f85>("sim_2f85", "1.0.0",
                                                          "force-limited two-pad gripper from the gripper description"))
