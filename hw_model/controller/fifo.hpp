#pragma once
// Fifo<T>: the subset of std::deque the units use for their internal queues (push_back,
// front, pop_front, size), as a ring of preallocated entries (a power of two) grown by
// doubling: no allocation per item once it has reached its largest size.
#include <cstddef>
#include <utility>
#include <vector>

namespace hab::ctl {

template <class T>
class Fifo {
public:
    bool empty() const { return size_ == 0; }
    size_t size() const { return size_; }
    const T& front() const { return ring_[head_]; }
    T& front() { return ring_[head_]; }
    const T& operator[](size_t i) const { return ring_[(head_ + i) & mask_]; }
    [[gnu::always_inline]] void push_back(const T& item) {
        if (size_ == ring_.size()) [[unlikely]] grow();
        ring_[(head_ + size_) & mask_] = item;
        ++size_;
    }
    template <class... Args>
    void emplace_back(Args&&... args) {
        push_back(T{std::forward<Args>(args)...});
    }
    void pop_front() {
        head_ = (head_ + 1) & mask_;
        --size_;
    }
    void clear() {
        head_ = 0;
        size_ = 0;
    }

private:
    [[gnu::noinline]] void grow() {
        std::vector<T> bigger(ring_.empty() ? 16 : ring_.size() * 2);
        for (size_t i = 0; i < size_; ++i) bigger[i] = std::move(ring_[(head_ + i) & mask_]);
        ring_ = std::move(bigger);
        head_ = 0;
        mask_ = ring_.size() - 1;
    }

    std::vector<T> ring_;
    size_t head_ = 0;
    size_t size_ = 0;
    size_t mask_ = 0;
};

}  // namespace hab::ctl
