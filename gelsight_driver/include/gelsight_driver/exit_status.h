/**
 * @file exit_status.h
 * @brief Lets the standalone driver node end with a non-zero status when its nodelet meets a fatal error
 *        (a bad video file, bad parameters). Process-wide; lives in the core library, which the node and the
 *        nodelet library share.
 */
#pragma once

namespace gelsight_driver
{
/// Set by the standalone node before it loads the nodelet: a fatal error then ends the process.
void setStandalone(bool standalone);
bool isStandalone();

/// Records a fatal error; the first non-zero code wins.
void reportFatal(int code);
/// 0, or the first code passed to reportFatal().
int exitStatus();

}  // namespace gelsight_driver
