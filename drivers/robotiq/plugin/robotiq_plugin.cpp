// Plugin shim: the Robotiq 2F-85 over Modbus RTU and over the URCap socket.
#include <boost/dll/alias.hpp>
#include <pilegrasp/robotiq/gripper_plugin.hpp>

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<pilegrasp::robotiq::Robotiq2F85Rtu>("robotiq_2f85", "1.0.0",
                                                                     "Robotiq 2F-85 over Modbus RTU (115200 8N1, slave 9)"),
    pilegrasp::make_plugin_entry<pilegrasp::robotiq::Robotiq2F85Urcap>("robotiq_2f85_urcap", "1.0.0",
                                                                       "Robotiq 2F-85 through the URCap ASCII socket (63352)"),
    pilegrasp::make_plugin_entry<pilegrasp::robotiq::Robotiq2F85RtuDryRun>(
        "robotiq_2f85_dry_run", "1.0.0", "Robotiq 2F-85 dry run: prints the Modbus RTU frames it would send, opens nothing"),
    pilegrasp::make_plugin_entry<pilegrasp::robotiq::Robotiq2F85UrcapDryRun>(
        "robotiq_2f85_urcap_dry_run", "1.0.0", "Robotiq 2F-85 URCap dry run: prints the socket lines it would send, connects to nothing"))
