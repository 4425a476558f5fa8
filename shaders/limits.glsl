// Limits every kernel must respect (see also docs/kernels.md).
//
// lavapipe (gallivm) counts the iterations of *all* loops of an invocation together and silently ends
// every loop once the total reaches 65535 (LP_MAX_TGSI_LOOP_ITERATIONS), to stop runaway shaders. Loops
// that the driver unrolls do not count. So a kernel's loops must total fewer than 65535 iterations per
// invocation: the host splits longer work (gemm's K, reduce_cols' columns) into chunks of at most
// kMaxLoopIterations, and kernels assume it.
const uint kMaxLoopIterations = 32768u;
