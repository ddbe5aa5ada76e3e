/**
 * @file frac_cal_store.c
 * @brief frac-ecu's calibration page in a file (frac_cal_store.h). The checks are the library's
 *        (frac_ecu_xcp_nvm_load); this file only reads and writes bytes.
 */
#define _POSIX_C_SOURCE 200809L

#include "frac_cal_store.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

frac_cal_store_result frac_cal_store_load(const char *path, frac_ecu_xcp *ex, char *msg, size_t msg_len)
{
    static uint8_t image[FRAC_ECU_XCP_NVM_BYTES + 1u]; /* one more: a longer file is refused, not cut */
    frac_ecu_xcp_nvm_result verdict;
    size_t n;
    int failed;
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        if (errno == ENOENT) {
            (void)snprintf(msg, msg_len, "%s: no stored calibration page yet; running on the built-in reference", path);
            return FRAC_CAL_STORE_NONE;
        }
        (void)snprintf(msg, msg_len, "%s: cannot read the stored calibration page (%s); running on the built-in "
                       "reference", path, strerror(errno));
        return FRAC_CAL_STORE_UNREADABLE;
    }
    n = fread(image, 1u, sizeof image, f);
    failed = ferror(f);
    (void)fclose(f);
    if (failed) {
        (void)snprintf(msg, msg_len, "%s: cannot read the stored calibration page (read error); running on the "
                       "built-in reference", path);
        return FRAC_CAL_STORE_UNREADABLE;
    }
    verdict = frac_ecu_xcp_nvm_load(ex, image, (uint32_t)n);
    if (verdict != FRAC_ECU_XCP_NVM_OK) {
        (void)snprintf(msg, msg_len, "%s: stored calibration page refused: %s; running on the built-in reference",
                       path, frac_ecu_xcp_nvm_describe(verdict));
        return FRAC_CAL_STORE_REFUSED;
    }
    (void)snprintf(msg, msg_len, "%s: stored calibration page loaded (%u B, CRC and A2L limits checked)", path,
                   (unsigned)n);
    return FRAC_CAL_STORE_LOADED;
}

/* fsync the directory holding `path`, so that the rename itself survives a power cut. */
static void sync_directory(const char *path)
{
    char dir[4096];
    const char *slash = strrchr(path, '/');
    size_t len;
    int fd;
    if (slash == NULL) {
        dir[0] = '.';
        len = 1u;
    } else {
        len = (slash == path) ? 1u : (size_t)(slash - path);
        if (len >= sizeof dir) {
            return;
        }
        memcpy(dir, path, len);
    }
    dir[len] = '\0';
    fd = open(dir, O_RDONLY);
    if (fd >= 0) {
        (void)fsync(fd);
        (void)close(fd);
    }
}

int frac_cal_store_write(const char *path, const frac_ecu_xcp *ex)
{
    uint8_t image[FRAC_ECU_XCP_NVM_BYTES];
    char tmp[4096];
    const uint32_t n = frac_ecu_xcp_nvm_image(ex, image, (uint32_t)sizeof image);
    FILE *f;
    int ok;
    if (n == 0u || snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp) {
        errno = EINVAL;
        return -1;
    }
    f = fopen(tmp, "wb");
    if (f == NULL) {
        return -1;
    }
    ok = fwrite(image, 1u, n, f) == n && fflush(f) == 0 && fsync(fileno(f)) == 0;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        const int saved = errno;
        (void)remove(tmp);
        errno = saved;
        return -1;
    }
    sync_directory(path);
    return 0;
}
