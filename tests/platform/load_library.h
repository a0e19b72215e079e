/*
 * Loading a shared library and looking up its functions, for the platform test programs:
 * LoadLibrary/GetProcAddress on Windows, dlopen/dlsym elsewhere. Both exit with status 2
 * and a message on failure.
 */
#ifndef LOAD_LIBRARY_H
#define LOAD_LIBRARY_H

#include <stdio.h>
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#ifdef _WIN32
static HMODULE library;
static void open_library(const char *path) {
    library = LoadLibraryA(path);
    if (!library) {
        fprintf(stderr, "LoadLibrary(%s) failed, error %lu\n", path, GetLastError());
        exit(2);
    }
}
static void *symbol(const char *name) {
    void *f = (void *)GetProcAddress(library, name);
    if (!f) {
        fprintf(stderr, "%s not exported\n", name);
        exit(2);
    }
    return f;
}
#else
static void *library;
static void open_library(const char *path) {
    library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        exit(2);
    }
}
static void *symbol(const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "%s not exported\n", name);
        exit(2);
    }
    return f;
}
#endif

#endif
