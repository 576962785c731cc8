/* status.c -- descriptions of ctgen_status codes, for error messages. */
#include "ctgen_runtime.h"

const char *ctgen_status_string(ctgen_status status)
{
    switch (status) {
    case CTGEN_OK: return "success";
    case CTGEN_ERR_ARG: return "invalid argument";
    case CTGEN_ERR_NQ: return "number of joints out of range or inconsistent";
    case CTGEN_ERR_SAMPLE_PERIOD:
        return "sample period is not a positive integer multiple of the step";
    case CTGEN_ERR_PLANT: return "plant (forward dynamics) evaluation failed";
    case CTGEN_ERR_CONTROLLER: return "controller evaluation failed";
    case CTGEN_ERR_DIVERGED: return "simulation diverged (non-finite state)";
    case CTGEN_ERR_LOG: return "row logging failed";
    case CTGEN_ERR_UNKNOWN_CONTROLLER: return "unknown controller";
    }
    return "unknown status";
}
