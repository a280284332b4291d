/*
 * version.c: dw_version through the C ABI.
 *
 *     version ASSET.dwa
 *
 * Checks that the library's ABI version is the header's DW_ABI_VERSION (and its major and
 * minor halves), that the asset format version it reports is the one in the asset's header
 * (bytes 4..6, little-endian), that either output may be NULL, and that a misaligned or
 * doubled output is refused with nothing written. Prints `abi <version> format <version>`,
 * one line per check, and exits 0 only if every one holds.
 */
#include "deepwarp.h"

#include <stdio.h>
#include <string.h>

static int failures = 0;

static void check(const char *what, int holds) {
    printf("%s %s\n", holds ? "ok" : "FAIL", what);
    if (!holds) failures++;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: version ASSET.dwa\n");
        return 2;
    }
    unsigned char head[6];
    FILE *f = fopen(argv[1], "rb");
    if (!f || fread(head, 1, sizeof head, f) != sizeof head) {
        fprintf(stderr, "version: cannot read %s\n", argv[1]);
        return 2;
    }
    fclose(f);
    uint32_t file_format = (uint32_t)head[4] | (uint32_t)head[5] << 8;

    uint32_t abi = 0, format = 0;
    check("dw_version", dw_version(&abi, &format) == DW_OK);
    printf("abi %u format %u\n", (unsigned)abi, (unsigned)format);
    check("the library's ABI is the header's", abi == DW_ABI_VERSION);
    check("same major", abi >> 16 == DW_ABI_VERSION_MAJOR);
    check("at least the header's minor", abi >= DW_ABI_VERSION);
    check("the halves make the version",
          DW_ABI_VERSION == (DW_ABI_VERSION_MAJOR << 16 | DW_ABI_VERSION_MINOR));
    check("the asset format is the asset's", format == file_format);

    uint32_t only = 0;
    check("NULL abi", dw_version(NULL, &only) == DW_OK && only == format);
    check("NULL format", dw_version(&only, NULL) == DW_OK && only == abi);
    check("both NULL", dw_version(NULL, NULL) == DW_OK);

    uint32_t words[4] = {7, 7, 7, 7};
    check("misaligned abi refused",
          dw_version((uint32_t *)((char *)words + 1), &words[2]) == DW_E_STORAGE_MISALIGNED);
    check("one buffer for both refused", dw_version(&words[1], &words[1]) == DW_E_OVERLAP);
    check("refused calls wrote nothing",
          words[0] == 7 && words[1] == 7 && words[2] == 7 && words[3] == 7);

    printf("%d failures\n", failures);
    return failures == 0 ? 0 : 1;
}
