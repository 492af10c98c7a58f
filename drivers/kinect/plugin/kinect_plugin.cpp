// Plugin shim: the Kinect v1 camera on libfreenect's sync API.
#include <boost/dll/alias.hpp>
#include <pilegrasp/kinect/kinect.hpp>

PILEGRASP_PLUGIN_LIBRARY(pilegrasp::make_plugin_entry<pilegrasp::kinect::KinectCamera>(
    "kinect", "1.0.0", "Kinect v1 via libfreenect 0.5.3: 11-bit depth to metres, registered to colour, own deadline"))
