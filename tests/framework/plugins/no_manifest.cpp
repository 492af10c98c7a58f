// A shared library that is not a pilegrasp plugin: it lacks the factory aliases.
extern "C" __attribute__((visibility("default"))) int not_a_plugin() { return 42; }
