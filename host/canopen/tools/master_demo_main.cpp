/* jaco2-master-demo -- the CANopen master from the command line (master_cli.h). */
#include "canopen/master_cli.h"

int main(int argc, char **argv) { return jaco2::canopen::master_cli(argc, argv); }
