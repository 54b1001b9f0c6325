namespace arthro::pipeline {
int main_cli(int argc, char** argv);
}

int main(int argc, char** argv) { return arthro::pipeline::main_cli(argc, argv); }
