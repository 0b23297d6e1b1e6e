/*
 * Test-only stand-in for Windows' bcryptprimitives.dll, which Wine 8 lacks.
 *
 * Rust's standard library takes its random seeds (HashMap keys) from ProcessPrng in
 * bcryptprimitives.dll, present on every Windows 10 and newer. This shim exports
 * ProcessPrng through advapi32's RtlGenRandom (SystemFunction036), which Wine has. The
 * test suite places it next to the harness executable under wine only; it never goes
 * into an FMU.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG n = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!SystemFunction036(data, n)) return FALSE;
        data += n;
        length -= n;
    }
    return TRUE;
}
