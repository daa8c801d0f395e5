#pragma once
// backdrive-sysid's parts: main.cpp dispatches to one of them.
//   manus_tables.cpp  backdrive-sysid manus-tables ...   (the MIT-MANUS inertias from 004's tables)
//   from_log.cpp      backdrive-sysid LOG --model ...    (dynamics from a logged run)

int manus_tables_main(int argc, char** argv);
int from_log_main(int argc, char** argv);
