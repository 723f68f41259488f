// The one definition of the device's lookup tables (declared in device/tables.h): their values
// are the host's constexpr tables, placed in constant memory when the module loads, so there is
// nothing to upload at run time.
#include "octrace/device/tables.h"

namespace octrace {
OCTRACE_ISA_BEGIN
namespace tables {

__constant__ ExitTable kExitDevice = make_exit_table();
__constant__ QuadrantTable kQuadrantDevice = make_quadrant_table();

}  // namespace tables
OCTRACE_ISA_END
}  // namespace octrace
