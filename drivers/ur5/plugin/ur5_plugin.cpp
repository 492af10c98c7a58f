// Plugin shim: exports the `ur5` arm and the `ur5_dry_run` arm.
#include <boost/dll/alias.hpp>
#include <pilegrasp/ur5/ur5_arm.hpp>

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<pilegrasp::ur5::Ur5Arm>("ur5", "1.0.0",
                                                         "UR5 over Dashboard, RTDE v2 and an uploaded register-handshake script"),
    pilegrasp::make_plugin_entry<pilegrasp::ur5::DryRunArm>("ur5_dry_run", "1.0.0",
                                                            "prints the PORT<TAB>payload lines the ur5 driver would send; no network"))
