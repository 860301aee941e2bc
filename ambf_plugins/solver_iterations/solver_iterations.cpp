// An AMBF 2.0 simulator plugin that sets the iteration count of Bullet's sequential-impulse
// solver, which AMBF leaves at Bullet's default of 10. With 10 iterations the joints of a
// chain are not rigid and an arm held by its exact gravity torques creeps; see the README.
//
//   ambf_simulator --plugins /path/to/libambf_force_solver_iterations.so -a robot.yaml
//
// The count is AMBF_SOLVER_ITERATIONS from the environment (200 if unset).
#include <afFramework.h>

#include <cstdlib>
#include <iostream>

namespace {

constexpr int kDefaultIterations = 200;

int requested_iterations() {
    const char* text = std::getenv("AMBF_SOLVER_ITERATIONS");
    if (text == nullptr) {
        return kDefaultIterations;
    }
    char* end = nullptr;
    long n = std::strtol(text, &end, 10);
    if (end == text || *end != '\0' || n < 1 || n > 100000) {
        std::cerr << "ambf-force solver iterations: AMBF_SOLVER_ITERATIONS=\"" << text
                  << "\" is not an integer in 1..100000; using " << kDefaultIterations << "\n";
        return kDefaultIterations;
    }
    return static_cast<int>(n);
}

class SolverIterations : public ambf::afSimulatorPlugin {
public:
    int init(int, char**, const ambf::afWorldPtr world) override {
        if (world == nullptr || world->m_bulletWorld == nullptr) {
            std::cerr << "ambf-force solver iterations: no Bullet world to configure\n";
            return -1;
        }
        btContactSolverInfo& info = world->m_bulletWorld->getSolverInfo();
        const int before = info.m_numIterations;
        info.m_numIterations = requested_iterations();
        std::cout << "ambf-force solver iterations: " << before << " -> " << info.m_numIterations
                  << std::endl;
        return 1;
    }
};

}  // namespace

AF_REGISTER_SIMULATOR_PLUGIN(SolverIterations)
