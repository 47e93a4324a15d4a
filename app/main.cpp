#include "app/cli.h"

int main(int argc, char** argv) {
    return suelo::cli_main(argc, argv);
}
