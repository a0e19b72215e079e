/*
 * Loads the unwind-probe library and calls unwind_probe(8): prints "caught" and exits 0
 * when the panic was caught inside the library with every frame cleaned up.
 * usage: unwind_probe_main LIBRARY
 */
#include "load_library.h"

typedef int (*unwind_probe_t)(unsigned int);

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: unwind_probe_main LIBRARY\n");
        return 2;
    }
    open_library(argv[1]);
    unwind_probe_t probe = (unwind_probe_t)symbol("unwind_probe");
    int caught = probe(8);
    printf("%s\n", caught ? "caught" : "not caught");
    return caught ? 0 : 1;
}
