/*
 * Test-only stand-in for Windows' bcryptprimitives.dll, which Rust's std imports for
 * ProcessPrng (its random source for HashMap keys) and which Windows 10 and later ship
 * but Wine 8 does not. Placed next to the harness so Wine's loader finds it first; it is
 * never packed into an .fmu. ProcessPrng fills the buffer from BCryptGenRandom, the
 * system RNG that Wine does implement, and like the real one always succeeds.
 */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size) {
    while (size > 0) {
        ULONG chunk = size > 0x40000000 ? 0x40000000 : (ULONG)size;
        if (BCryptGenRandom(NULL, data, chunk, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) return FALSE;
        data += chunk;
        size -= chunk;
    }
    return TRUE;
}
