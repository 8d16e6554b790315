// LD_PRELOAD shim for the kmscube scenario only. Debian 12's kmscube (git 2021-01-03)
// passes gbm_bo_get_modifier()'s answer to drmModeAddFB2WithModifiers with
// DRM_MODE_FB_MODIFIERS even when it is DRM_FORMAT_MOD_INVALID, which kms_swrast returns;
// bochs then refuses the mode ("Invalid pixel format XR24, modifier 0xffffffffffffff").
// Saying LINEAR (0, what a dumb buffer is) makes kmscube use plain AddFB2.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdint.h>

struct gbm_bo;

uint64_t gbm_bo_get_modifier(struct gbm_bo* bo)
{
    static uint64_t (*real)(struct gbm_bo*);
    if (!real) real = (uint64_t(*)(struct gbm_bo*))dlsym(RTLD_NEXT, "gbm_bo_get_modifier");
    const uint64_t modifier = real(bo);
    return modifier == 0x00ffffffffffffffull ? 0 : modifier;
}
